"""Strict reading of the OpenMM XML files a run is made of: a System, an Integrator, a State.

    from openmmselm.tools.xmlinput import readXml, InputError
    system = readXml('system.xml', 'System')

OpenMM 7.7 reads the numbers of these files leniently: mass="abc" and 1e-400 as 0, 0x10 as 16, 1.5x as 1.5, an
index 1.5 as 1, a flag "true" as 0. readXml refuses every such attribute before the object is used, with an
InputError (a ValueError) of one line naming the file, the element (its path from the root, [i] the 0-based index
among the siblings of its name: Particles/Particle[3] is particle 3) and the attribute, and saying what is allowed.

A number is read as the integrator's own XML proxy reads it: the whole text a decimal number (an optional sign,
digits with an optional point, an optional exponent: no spaces, no hexadecimal, inf or nan), and in the range of a
double (0, or a magnitude from the smallest normal double to the largest: 1e-400 and 1e-310 are out of range, not
0 or a subnormal). The checks, in order:

1. The text is well-formed XML and holds the kind asked for (its root element <System>, <Integrator> or <State>).
2. The attributes of known meaning (KNOWN) are numbers in their ranges: a mass >= 0, a step > 0, ...
3. OpenMM reads the file and writes back what it read. Every attribute it writes as a number must be, in the file,
   a number of that same value. This covers every Force and Integrator, OpenMM's or a plugin's, without a list of
   their attributes: a number OpenMM would misread is refused, as is an integer or flag that is not one (OpenMM reads
   an index 1.5 as 1, a flag 2 as 1). Where OpenMM writes a list in another order or fewer of its elements (a set of
   particles, which it sorts and rids of repeats), each value in the file must be one it writes there. Only the
   versions (version, openmmVersion) are left to OpenMM's proxies, which write their own.

Where OpenMM's own reader refuses a file (a value it checks as it reads), its message follows the file's name.
"""
import math
import re
import sys

NUMBER = re.compile(r'[+-]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][+-]?[0-9]+)?')
NONZERO_MANTISSA = re.compile(r'[^eE]*[1-9]')
NOT_DECIMAL = 'is not a decimal number (an optional sign, digits with an optional point, an optional exponent: 300, -0.5, 3e2)'
OUT_OF_RANGE = 'is not a number in the range of a double (0, or a magnitude from %r to %r)' % (sys.float_info.min, sys.float_info.max)
KINDS = ('System', 'Integrator', 'State')
# How OpenMM writes the non-finite doubles it holds.
NON_FINITE = {'Infinity': math.inf, '-Infinity': -math.inf, 'NaN': math.nan}
# Written by each proxy in its own version, whatever the file held.
VERSIONS = ('version', 'openmmVersion')


class InputError(ValueError):
    """A file or a command-line option that is refused; its message is one line naming it and what is allowed."""


def decimal(text):
    """The number text holds, read strictly (see the module's docstring); ValueError with NOT_DECIMAL or OUT_OF_RANGE."""
    if NUMBER.fullmatch(text) is None:
        raise ValueError(NOT_DECIMAL)
    value = float(text)
    # float reads 1e-400 as 0 and 1e-310 as a subnormal; a zero is zero only if its digits are.
    if value == 0.0 and NONZERO_MANTISSA.match(text) or value != 0.0 and not sys.float_info.min <= abs(value) <= sys.float_info.max:
        raise ValueError(OUT_OF_RANGE)
    return value


def _positive(value, element):
    return value > 0


def _nonNegative(value, element):
    return value >= 0


def _any(value, element):
    return True


def _stepSize(value, element):
    # A variable-step integrator's file holds the step it last took: 0 before its first.
    return value > 0 or value == 0 and element.get('type', '').startswith('Variable')


# (root kind, element path below the root, attributes, test(value, element), what is allowed): the numbers whose
# meaning is known, read strictly before OpenMM reads the file.
KNOWN = [
    ('System', ('Particles', 'Particle'), ('mass',), _nonNegative, 'a mass must be >= 0 Da (0 holds the particle fixed)'),
    ('System', ('Constraints', 'Constraint'), ('d',), _positive, 'a constraint distance must be > 0 nm'),
    ('Integrator', (), ('stepSize',), _stepSize, 'the step size must be > 0 ps (or 0 for a variable-step integrator)'),
    ('Integrator', (), ('temperature',), _nonNegative, 'the temperature must be >= 0 K'),
    ('Integrator', (), ('friction',), _nonNegative, 'the friction must be >= 0 /ps'),
    ('Integrator', (), ('constraintTolerance', 'errorTol'), _positive, 'a tolerance must be > 0'),
] + [(kind, ('PeriodicBoxVectors', vector), (axis,), _positive, "a box vector's diagonal component must be > 0 nm")
     for kind in ('System', 'State') for vector, axis in (('A', 'x'), ('B', 'y'), ('C', 'z'))
] + [(kind, ('PeriodicBoxVectors', vector), axes, _any, None)
     for kind in ('System', 'State') for vector, axes in (('A', ('y', 'z')), ('B', ('x', 'z')), ('C', ('x', 'y')))
] + [  # Numbers OpenMM checks as it reads them: read here first, so that a misread one is named (OpenMM keeps its ranges).
    ('System', ('Forces', 'Force'), ('frequency', 'particlesPerSet'), _any, None),
    ('System', ('Forces', 'Force', 'Maps', 'Map'), ('size',), _any, None),
    ('System', ('Forces', 'Force', 'Functions', 'Function'), ('min', 'max', 'xmin', 'xmax', 'ymin', 'ymax', 'zmin', 'zmax', 'xsize', 'ysize', 'zsize'),
     _any, None),
    ('Integrator', (), ('collisionFrequency', 'numYS', 'numMTS', 'chainLength'), _any, None)]
_KNOWN_AT = {}   # (root kind, path below the root) -> [(attributes, test, what is allowed)]
for _rule in KNOWN:
    _KNOWN_AT.setdefault(_rule[:2], []).append(_rule[2:])


def _isListOf(parent, tag):
    return parent in (tag + 's', tag[:-1] + 'ies')


def _rootName(root):
    return '%s(%s)' % (root.tag, root.get('type')) if root.tag == 'Integrator' and root.get('type') else root.tag


def _where(chain):
    """The path of the last element of chain, [(element, its index among its parent's children of its tag)] from the
    root: tag, or tag[i] in a list (Particles/Particle[i], Bonds/Bond[i], ...) and where the tag repeats."""
    parts = [_rootName(chain[0][0])]
    for (parent, _), (element, index) in zip(chain, chain[1:]):
        listed = _isListOf(parent.tag, element.tag) or sum(1 for child in parent if child.tag == element.tag) > 1
        name = '%s[%d]' % (element.tag, index) if listed else element.tag
        if element.tag in ('Force', 'Integrator') and element.get('type') is not None:
            name += '(%s)' % element.get('type')
        parts.append(name)
    return '/'.join(parts)


def _groups(element):
    """element's children by tag, each group in document order."""
    groups = {}
    for child in element:
        groups.setdefault(child.tag, []).append(child)
    return groups


def _refuse(path, chain, name, text, why):
    raise InputError('%s: %s: %s="%s" %s' % (path, _where(chain), name, text, why))


def _checkKnown(path, root):
    def visit(element, chain, tags):
        for names, test, allowed in _KNOWN_AT.get((root.tag, tags), ()):
            for name in names:
                text = element.get(name)
                if text is None:
                    continue
                try:
                    value = decimal(text)
                except ValueError as error:
                    _refuse(path, chain, name, text, '%s; %s' % (error, allowed) if allowed else str(error))
                if not test(value, element):
                    _refuse(path, chain, name, text, 'is not allowed: ' + allowed)
        for tag, children in _groups(element).items():
            for i, child in enumerate(children):
                visit(child, chain + [(child, i)], tags + (tag,))
    visit(root, [(root, 0)], ())


def _isNumber(written):
    return written is not None and (NUMBER.fullmatch(written) is not None or written in NON_FINITE)


def _value(written):
    return NON_FINITE[written] if written in NON_FINITE else float(written)


AS_WRITTEN = 'write the value it is to have (an integer where OpenMM expects one, 0 or 1 for a flag)'


def _checkAsWritten(path, root):
    """The file is exactly what OpenMM writes for what it read: each number OpenMM wrote must still be a decimal in range
    (OpenMM writes Infinity, NaN and subnormals as they are)."""
    def visit(element, chain):
        for name, text in element.attrib.items():
            if name not in VERSIONS and _isNumber(text):
                try:
                    decimal(text)
                except ValueError as error:
                    _refuse(path, chain, name, text, str(error))
        for children in _groups(element).values():
            for i, child in enumerate(children):
                visit(child, chain + [(child, i)])
    visit(root, [(root, 0)])


def _checkAsRead(path, original, rewritten):
    """Every attribute OpenMM writes back as a number (rewritten) is, in the file (original), that number. Elements
    are matched by their tag and index among their siblings. Where OpenMM writes a list in another order or fewer of
    its elements (a set of particles, which it sorts and rids of repeats), each value in the file must be one OpenMM
    writes there, and the numbers are the attributes OpenMM writes as numbers in each of its elements."""
    def compareGroup(parentChain, children, copies):
        """The elements of one tag under one parent, and OpenMM's copies of them."""
        numeric = {}
        for copy in copies:
            for name, written in copy.attrib.items():
                numeric[name] = numeric.get(name, True) and name not in VERSIONS and _isNumber(written)
        paired = len(copies) == len(children)
        inFile = {name: [] for name, isNumber in numeric.items() if isNumber}
        # Pass 1: each number a decimal in range (the text alone decides, so the element named is the one).
        for i, child in enumerate(children):
            for name, text in child.attrib.items():
                if name in inFile:
                    try:
                        inFile[name].append((i, text, decimal(text)))
                    except ValueError as error:
                        copy = copies[i].get(name) if paired else None
                        _refuse(path, parentChain + [(child, i)], name, text, str(error) + ('; OpenMM would read it as %s' % copy if copy else ''))
        # Pass 2: OpenMM read them as written, in place or in another order.
        for name, found in inFile.items():
            written = [copy.get(name) for copy in copies if name in copy.attrib]
            read = [_value(text) for text in written]
            values = [value for _, _, value in found]
            if values == read or sorted(values) == sorted(read):
                continue
            differ = [k for k in range(len(values)) if values[k] != read[k]] if len(read) == len(values) else []
            if len(differ) == 1:   # one value misread, in its place
                i, text, _ = found[differ[0]]
                _refuse(path, parentChain + [(children[i], i)], name, text, 'is read by OpenMM as %s: %s' % (written[differ[0]], AS_WRITTEN))
            unread = [(i, text) for i, text, value in found if value not in read]
            if unread or differ:
                i, text = unread[0] if unread else found[differ[0]][:2]
                shown = sorted(set(written), key=_value)
                _refuse(path, parentChain + [(children[i], i)], name, text, 'is not read by OpenMM as written: it reads %s for the %s of these '
                        '<%s>; %s' % (', '.join(shown[:6]) + (', ...' if len(shown) > 6 else ''), name, children[i].tag, AS_WRITTEN))
            # Otherwise fewer values, each one in the file: repeats, which OpenMM drops.
        if paired:
            for i, (child, copy) in enumerate(zip(children, copies)):
                compareChildren(child, copy, parentChain + [(child, i)])

    def compareChildren(a, b, chain):
        copies = _groups(b)
        for tag, children in _groups(a).items():
            compareGroup(chain, children, copies.get(tag, []))

    compareGroup([], [original], [rewritten])


def readXml(path, kind=None):
    """The OpenMM object in the XML file path, read strictly (see the module's docstring); kind, if given, the one
    expected there: 'System', 'Integrator' or 'State'. InputError naming the file when it is refused."""
    import xml.etree.ElementTree as ElementTree
    import openmm as mm
    import openmmselm
    if kind is not None and kind not in KINDS:
        raise ValueError('readXml: kind must be one of %s, not %r' % (', '.join(KINDS), kind))
    openmmselm.loadPlugins()   # XmlSerializer then knows SELMChannelIntegrator
    try:
        with open(path, encoding='utf-8') as f:
            text = f.read()
    except UnicodeDecodeError as error:
        raise InputError('%s is not an OpenMM XML file: it is not UTF-8 text (%s)' % (path, error)) from None
    except OSError as error:
        raise InputError('%s cannot be read: %s' % (path, error.strerror or error)) from None
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError as error:
        # Checked before OpenMM sees the text: OpenMM 7.7's XML reader reads past the end of a document cut inside a tag.
        raise InputError('%s is not well-formed XML (%s); it may be truncated' % (path, error)) from None
    wanted = 'an OpenMM ' + (kind or 'System, Integrator or State')
    if root.tag not in KINDS or kind is not None and root.tag != kind:
        found = 'an OpenMM ' + _rootName(root) if root.tag in KINDS else 'the root element <%s>' % root.tag
        raise InputError('%s holds %s where %s is expected' % (path, found, wanted))
    _checkKnown(path, root)
    deserialize = {'System': mm.XmlSerializer.deserializeSystem, 'Integrator': mm.XmlSerializer._deserializeIntegrator,
                   'State': mm.XmlSerializer._deserializeState}[root.tag]
    try:
        read = deserialize(text)
    except mm.OpenMMException as error:
        raise InputError('%s: OpenMM cannot read the %s: %s' % (path, root.tag, str(error).strip())) from None
    rewritten = mm.XmlSerializer.serialize(read)
    if rewritten == text:
        _checkAsWritten(path, root)   # as OpenMM writes it (a file it wrote): the same numbers, without a second parse
    else:
        _checkAsRead(path, root, ElementTree.fromstring(rewritten))
    return read
