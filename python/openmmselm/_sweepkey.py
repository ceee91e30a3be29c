"""A sweep run's key (openmmselm.sweep): a SHA-256 of everything that determines its result, and what changed
between two keys' parts.

The parts: the run's settings (less those that change no result: its labels, dask resources and how often it
writes resume points), the source files of the code it names (its builder's or function's file), the contents
of its scene files (system, integrator, state), and the plugin (openmmselm's version, a hash of its shared
libraries, OpenMM's version). Code that those source files import is not part of the key, apart from the plugin.
"""
import functools
import glob
import hashlib
import importlib.util
import json
import os

__all__ = ['keyParts', 'keyOf', 'changes', 'extendsOnly', 'sceneKey', 'fileHash', 'SETTINGS_WITHOUT_EFFECT']

#: Run settings that key nothing: they change no result.
SETTINGS_WITHOUT_EFFECT = ('params', 'labels', 'resources')
RECORD_WITHOUT_EFFECT = ('resumeEvery',)


def fileHash(path):
    """SHA-256 of a file's bytes, or None when there is no such file."""
    digest = hashlib.sha256()
    try:
        with open(path, 'rb') as f:
            for block in iter(lambda: f.read(1 << 20), b''):
                digest.update(block)
    except OSError:
        return None
    return digest.hexdigest()


def targetFile(target):
    """The source file of a 'module:function' or 'path/file.py:function' target, or None when not found."""
    module = str(target).rpartition(':')[0]
    if module.endswith('.py'):
        return os.path.abspath(module)
    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return None
    return spec.origin if spec is not None and spec.origin and os.path.exists(spec.origin) else None


@functools.lru_cache(maxsize=None)
def pluginIdentity():
    """openmmselm's version, a SHA-256 over its shared libraries (the API library, the SWIG module and the kernel
    plugins: a rebuild with other code changes it) and OpenMM's version."""
    import openmmselm
    from . import _paths
    package = os.path.dirname(os.path.abspath(openmmselm.__file__))
    libraries = glob.glob(os.path.join(package, '*.so'))
    try:                       # the package's metadata: no need to load OpenMM's libraries here
        import importlib.metadata
        openmmVersion = importlib.metadata.version('OpenMM')
    except ImportError:
        try:
            import openmm.version
            openmmVersion = openmm.version.version
        except ImportError:
            openmmVersion = None
    plugins = _paths.PLUGIN_DIRECTORY
    if plugins is None:
        try:
            import openmm
            plugins = openmm.Platform.getDefaultPluginsDirectory()
            libraries += glob.glob(os.path.join(plugins, '*SELM*.so'))
        except ImportError:
            pass
    else:
        libraries += glob.glob(os.path.join(plugins, '*.so'))
    digest = hashlib.sha256()
    for path in sorted(libraries):
        digest.update(('%s %s;' % (os.path.basename(path), fileHash(path))).encode())
    return {'version': getattr(openmmselm, '__version__', None), 'libraries': digest.hexdigest(), 'openmm': openmmVersion}


def keyParts(settings):
    """The parts of the key of a run with these settings (Run.settings())."""
    kept = {k: v for k, v in settings.items() if k not in SETTINGS_WITHOUT_EFFECT}
    kept['record'] = {k: v for k, v in (kept.get('record') or {}).items() if k not in RECORD_WITHOUT_EFFECT}
    sources = {}
    for name in ('builder', 'function'):
        if settings.get(name):
            path = targetFile(settings[name])
            sources[name] = {'file': path, 'sha256': fileHash(path) if path else None}
    files = {name: fileHash(settings[name]) for name in ('system', 'integrator', 'state') if settings.get(name)}
    return {'settings': kept, 'sources': sources, 'files': files, 'plugin': dict(pluginIdentity())}


def keyOf(parts):
    return hashlib.sha256(json.dumps(parts, sort_keys=True).encode()).hexdigest()


def _flatten(value, prefix=''):
    """{'record': {'interval': 10}} -> {'record.interval': 10}."""
    if isinstance(value, dict) and value:
        out = {}
        for k, v in value.items():
            out.update(_flatten(v, prefix + str(k) + '.'))
        return out
    return {prefix[:-1]: value}


def _short(value):
    text = json.dumps(value, sort_keys=True)
    return text if len(text) <= 60 else text[:57] + '...'


def changes(old, new):
    """What differs between two keys' parts, as short phrases ('steps 300 -> 400', 'the builder's source
    (path)', ...)."""
    old, new = old or {}, new or {}
    said = []
    a, b = _flatten(old.get('settings', {})), _flatten(new.get('settings', {}))
    for name in sorted(set(a) | set(b)):
        if a.get(name) != b.get(name):
            said.append('%s %s -> %s' % (name, _short(a.get(name)), _short(b.get(name))))
    for name in sorted(set(old.get('sources', {})) | set(new.get('sources', {}))):
        before, after = old.get('sources', {}).get(name), new.get('sources', {}).get(name)
        if before != after:
            said.append("the %s's source (%s)" % (name, (after or before or {}).get('file')))
    for name in sorted(set(old.get('files', {})) | set(new.get('files', {}))):
        if old.get('files', {}).get(name) != new.get('files', {}).get(name):
            said.append('the %s file' % name)
    before, after = old.get('plugin', {}), new.get('plugin', {})
    for name, what in (('version', "openmmselm's version"), ('openmm', "OpenMM's version")):
        if before.get(name) != after.get(name):
            said.append('%s %s -> %s' % (what, before.get(name), after.get(name)))
    if before.get('libraries') != after.get('libraries'):
        said.append("the plugin's libraries (a rebuild with other code)")
    if not said and old != new:
        said.append('the key')
    return said


def extendsOnly(old, new):
    """Whether new differs from old only in more recorded steps (a simulation's recording then grows)."""
    if not old or not new:
        return False
    a, b = dict(old.get('settings', {})), dict(new.get('settings', {}))
    stepsA, stepsB = a.pop('steps', None), b.pop('steps', None)
    same = {k: v for k, v in old.items() if k != 'settings'} == {k: v for k, v in new.items() if k != 'settings'}
    return same and a == b and isinstance(stepsA, int) and isinstance(stepsB, int) and stepsB > stepsA


def sceneKey(parts):
    """The key of a run's scene/ folder: what its files are made from (builder and its source, builder arguments,
    integrator settings, the integrator file, the plugin)."""
    settings = parts.get('settings', {})
    return keyOf({'builder': settings.get('builder'), 'builderArgs': settings.get('builderArgs'),
                  'integratorSettings': settings.get('integratorSettings'), 'source': parts.get('sources', {}).get('builder'),
                  'integrator': parts.get('files', {}).get('integrator'), 'plugin': parts.get('plugin')})
