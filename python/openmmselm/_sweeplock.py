"""One writer per run folder (openmmselm.sweep): FOLDER/lock.json names the process that holds the folder (host,
pid, a token) and carries a heartbeat time that the holder refreshes while it lives.

A lock is stale, and is taken over, when its process is gone (same host, pid no longer running) or its heartbeat
is older than `timeout` seconds (a holder on another host, or a pid reused); a live one is not. The file is made
with a hard link of a whole temporary file, so it never exists half written, and a stale one is taken over by
renaming it away, which only one taker can do.
"""
import json
import os
import socket
import sys
import threading
import time
import uuid

__all__ = ['FolderLock', 'pidAlive']

#: Seconds without a heartbeat after which a lock is stale, and between heartbeats.
TIMEOUT = 60.0
HEARTBEAT = 5.0


def pidAlive(pid):
    """Whether process pid runs on this host (a zombie does not)."""
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    try:
        with open('/proc/%d/stat' % int(pid)) as f:
            return f.read().rpartition(')')[2].split()[0] != 'Z'
    except OSError:
        return True


class FolderLock:
    """The lock of one folder. acquire() takes it (or a stale one), start() refreshes its heartbeat from a thread,
    release() gives it back. `stopping()` marks it as about to be released, so that a waiting taker waits."""

    def __init__(self, folder, timeout=TIMEOUT, heartbeat=HEARTBEAT, about=None):
        """about: more JSON-able entries for the lock file (the sweep's worker address)."""
        self.path = os.path.join(folder, 'lock.json')
        self.about = dict(about or {})
        self.timeout, self.heartbeat = float(timeout), float(heartbeat)
        self.host, self.pid, self.token = socket.gethostname(), os.getpid(), uuid.uuid4().hex
        self.started = time.time()
        self._stopping = False
        self._thread, self._quit = None, threading.Event()

    # -- reading -----------------------------------------------------------------------------------

    def holder(self):
        """The lock file's content, or None when there is none (or it cannot be read)."""
        try:
            with open(self.path) as f:
                return json.load(f)
        except (OSError, ValueError):
            return None

    def staleness(self, holder, now=None):
        """Why the lock `holder` is stale (a sentence), or None when it is live."""
        now = time.time() if now is None else now
        age = now - float(holder.get('heartbeat', 0))
        if holder.get('host') == self.host:
            # On this host the process itself answers: a live one may be inside a long block of steps.
            if not pidAlive(holder.get('pid', -1)):
                return 'its process %s on %s is gone' % (holder.get('pid'), self.host)
            return None
        if age > self.timeout:
            return 'its heartbeat is %.0f s old (more than %.0f s)' % (age, self.timeout)
        return None

    @staticmethod
    def describe(holder, now=None):
        now = time.time() if now is None else now
        return 'held by %s pid %s (heartbeat %.0f s ago)' % (holder.get('host'), holder.get('pid'),
                                                            now - float(holder.get('heartbeat', 0)))

    def ours(self):
        holder = self.holder()
        return holder is not None and holder.get('token') == self.token

    # -- taking and giving back ----------------------------------------------------------------------

    def _content(self):
        return {**self.about, 'host': self.host, 'pid': self.pid, 'token': self.token, 'started': self.started,
                'heartbeat': time.time(), 'stopping': self._stopping}

    def _writeTemporary(self):
        temporary = '%s.%s.tmp' % (self.path, self.token)
        with open(temporary, 'w') as f:
            json.dump(self._content(), f)
        return temporary

    def tryAcquire(self):
        """Take the lock if it is free or stale. Returns (True, None) or (False, the live holder's content)."""
        os.makedirs(os.path.dirname(self.path), exist_ok=True)
        for _ in range(10):
            temporary = self._writeTemporary()
            try:
                os.link(temporary, self.path)
                return True, None
            except FileExistsError:
                pass
            finally:
                os.remove(temporary)
            holder = self.holder()
            if holder is None:       # removed between our link and our read, or unreadable: look again
                if os.path.exists(self.path) and time.time() - os.path.getmtime(self.path) > self.timeout:
                    self._moveAway(None)
                continue
            if self.staleness(holder) is None:
                return False, holder
            self._moveAway(holder)
        holder = self.holder()
        return False, holder or {}

    def _moveAway(self, stale):
        """Rename the stale lock away (one taker succeeds), putting it back if it was not the one judged stale."""
        moved = '%s.stale-%s' % (self.path, self.token)
        try:
            os.rename(self.path, moved)
        except FileNotFoundError:
            return
        try:
            with open(moved) as f:
                content = json.load(f)
        except (OSError, ValueError):
            content = None
        if stale is not None and (content or {}).get('token') != stale.get('token'):
            try:                     # another taker's fresh lock: give it back
                os.link(moved, self.path)
            except FileExistsError:
                pass
        os.remove(moved)

    def acquire(self, grace=1.0, wait=None):
        """Take the lock, waiting up to `grace` seconds for a live holder to go, and as long as `wait` (default:
        the timeout) for one that is stopping (a stopped or orphaned run writing its resume point). Returns None
        when taken, else the live holder's content."""
        wait = self.timeout if wait is None else wait
        start = time.time()
        while True:
            taken, holder = self.tryAcquire()
            if taken:
                return None
            waited = time.time() - start
            if waited >= (wait if holder.get('stopping') else grace):
                return holder
            time.sleep(0.1)

    def start(self, tick=None):
        """Refresh the heartbeat every `heartbeat` seconds from a thread; tick(), if given, is called five times a
        second (the run checks its parent there)."""
        def beat():
            last = time.time()
            while not self._quit.wait(0.2):
                try:           # the heartbeat outlives any one failure (a full disk, a file system hiccup)
                    if tick is not None:
                        tick()
                    if time.time() - last >= self.heartbeat:
                        self.refresh()
                        last = time.time()
                except Exception as error:
                    print('openmmselm lock heartbeat: %s: %s' % (type(error).__name__, error), file=sys.stderr)
        self._thread = threading.Thread(target=beat, name='lock heartbeat', daemon=True)
        self._thread.start()

    def refresh(self):
        """Rewrite the heartbeat (only while the lock is still ours)."""
        if self.ours():
            os.replace(self._writeTemporary(), self.path)

    def stopping(self):
        """Mark the lock as about to be released (a waiting taker waits for it rather than giving up)."""
        self._stopping = True
        self.refresh()

    def release(self):
        self._quit.set()
        if self._thread is not None and self._thread is not threading.current_thread():
            self._thread.join(timeout=5)
        if self.ours():
            os.remove(self.path)
