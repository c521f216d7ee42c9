"""pythonfmu 0.7's reference counting: what the slaves compensate (shipped inside each FMU).

pythonfmu 0.7 (``PySlaveInstance.cpp``) gets two references wrong, and the
slaves compensate each exactly (docs/fmu.md, "pythonfmu 0.7's reference
counts"), so that an instance is freed by ``fmi2FreeInstance``: its
``findClass`` re-executes the slave module at every ``fmi2Instantiate`` and
releases a reference to the module's dict that it never owned
(:class:`SlaveMeta`, :func:`_rerun`; what it still leaks per instantiation
is its list and bytes of :data:`_KEY_MRO`, about 0.25 kB), and every Python
exception (``fmi2Fatal``) releases the slave "class", the instance and its
log queue once too many (:func:`_hosted_class`, :class:`_PythonfmuEntry`).
Instances that Python code creates itself (tools, tests, the build) are
plain slave instances and compensate nothing.

:class:`SlaveMeta` is the metaclass of ``fmi_common.SlaveBase``; nothing
else of this module is used elsewhere.  The build ships it beside
``fmi_common.py`` in the FMU's private package, where it imports that
package's copy of pythonfmu relatively; imported from ``fmu_src/`` itself
(tools, tests) it uses the installed pythonfmu.
"""

from __future__ import annotations

import ctypes
import sys
import weakref

if __package__:     # inside an FMU's private package: its own copy of pythonfmu
    from .pythonfmu import Fmi2Slave
else:               # imported from fmu_src/ (tools, tests): the installed pythonfmu
    from pythonfmu import Fmi2Slave

__all__ = ["SlaveMeta"]

_incref = ctypes.PYFUNCTYPE(None, ctypes.py_object)(("Py_IncRef", ctypes.pythonapi))
_incref.__doc__ = "Add one reference to an object (one that pythonfmu 0.7 releases too many)."

#: the name under which pythonfmu finds the slave "class" (module ``__getattr__``)
_ENTRY = "_frictionfmu_pythonfmu_entry"
#: the instance methods pythonfmu 0.7 calls (PySlaveInstance.cpp)
_CALLED = ("setup_experiment", "enter_initialization_mode", "exit_initialization_mode", "do_step",
           "terminate", "get_integer", "get_real", "get_boolean", "get_string", "set_integer",
           "set_real", "set_boolean", "set_string", "_get_fmu_state", "_set_fmu_state")
_CO_OPTIMIZED = 0x0001      # code flag of a function body (module and exec'd code lack it)


class _FixedRepr:
    """An object whose ``repr`` is one preallocated string (calling it allocates nothing)."""

    __slots__ = ("_text",)

    def __init__(self, text):
        self._text = sys.intern(text)

    def __repr__(self):
        return self._text


#: what ``findClass`` reads as ``__mro__`` of the key class: its regex ``<class '...\.(\w+)'``
#: must find ``Fmi2Slave`` at index >= 1; fixed reprs, so that what it leaks per instantiation
#: is its list of two and two short bytes objects (about 0.25 kB instead of 0.9 kB)
_KEY_MRO = (_FixedRepr("<frictionfmu pythonfmu entry>"), _FixedRepr("<class 'frictionfmu.Fmi2Slave'>"))


class _KeyMeta(type(Fmi2Slave)):
    """Metaclass of :class:`_PythonfmuKey`: its ``__mro__`` attribute is :data:`_KEY_MRO`
    (Python's own method resolution uses the type's MRO slot, not this attribute)."""

    @property
    def __mro__(cls):
        return _KEY_MRO


class _PythonfmuKey(Fmi2Slave, metaclass=_KeyMeta):
    """The one class left in ``findClass``'s namespace: an ``Fmi2Slave`` by name only."""


class _PythonfmuEntry:
    """pythonfmu 0.7's slave "class" of ONE instance (its ``pClass_``).

    Called once (``fmi2Instantiate``; again on ``fmi2Reset``) it makes the
    instance, of the slave's :func:`_hosted_class`; it serializes states
    (``_fmu_state_to_bytes`` / ``_from_bytes``, which pythonfmu calls on the
    class).  An exception leaving these adds back the references pythonfmu's
    ``cleanPyObject`` releases too many: the entry's own, the instance's and
    its log queue's.
    """

    __slots__ = ("_cls", "_instance")

    def __init__(self, cls):
        self._cls = cls
        self._instance = None

    def __call__(self, **kwargs):
        try:
            inst = self._cls(**kwargs)
        except BaseException:
            old = self._instance() if self._instance is not None else None
            if old is not None:
                # fmi2Reset: initialize() released the old instance and queue without
                # forgetting them, cleanPyObject releases them and the entry again, and
                # fmi2FreeInstance once more
                _incref(self)
                for _ in range(2):
                    old._pythonfmu_dropped(entry=False)
            raise
        inst._pythonfmu_entry = self
        self._instance = weakref.ref(inst)
        return inst

    def _dropped(self):
        _incref(self)
        inst = self._instance() if self._instance is not None else None
        if inst is not None:
            inst._pythonfmu_dropped(entry=False)

    def _class_call(self, name, arg):
        """``cls.<name>(arg)`` of the slave class; an exception first compensates ``cleanPyObject``."""
        try:
            return getattr(self._cls, name)(arg)
        except BaseException:
            self._dropped()
            raise

    def _fmu_state_to_bytes(self, state):
        return self._class_call("_fmu_state_to_bytes", state)

    def _fmu_state_from_bytes(self, data):
        return self._class_call("_fmu_state_from_bytes", data)


def _boundary(impl, name):
    """``impl`` as called by pythonfmu: an exception first compensates ``cleanPyObject``."""
    def call(self, *args):
        try:
            return impl(self, *args)
        except BaseException:
            self._pythonfmu_dropped()
            raise
    call.__name__ = call.__qualname__ = name
    return call


def _hosted_class(cls):
    """The subclass of the slave class ``cls`` whose instances pythonfmu 0.7 hosts (made once)."""
    hosted = cls.__dict__.get("_pythonfmu_hosted")
    if hosted is not None:
        return hosted
    base_queue = cls._get_log_queue

    def _get_log_queue(self):
        queue = base_queue(self)
        self._pythonfmu_queue = queue        # pythonfmu's pMessages_
        return queue

    def _pythonfmu_dropped(self, entry=True):
        _incref(self)
        queue = getattr(self, "_pythonfmu_queue", None)
        if queue is not None:
            _incref(queue)
        if entry:
            _incref(self._pythonfmu_entry)

    ns = {name: _boundary(getattr(cls, name), name) for name in _CALLED}
    ns.update(_get_log_queue=_get_log_queue, _pythonfmu_dropped=_pythonfmu_dropped,
              __module__=cls.__module__, __qualname__=cls.__qualname__,
              __doc__=f"{cls.__name__} as hosted by pythonfmu 0.7 (pythonfmu_refs: reference counting).")
    hosted = type(cls)(cls.__name__, (cls,), ns)
    cls._pythonfmu_hosted = hosted
    return hosted


def _module_getattr(cls, previous):
    """The slave module's ``__getattr__``: a new :class:`_PythonfmuEntry` for :data:`_ENTRY`."""
    def __getattr__(name):
        if name == _ENTRY:
            return _PythonfmuEntry(_hosted_class(cls))
        if previous is not None:
            return previous(name)
        raise AttributeError(f"module {cls.__module__!r} has no attribute {name!r}")
    __getattr__._frictionfmu_entry = True
    return __getattr__


def _rerun(frame, cls) -> None:
    """The slave module is being re-executed by pythonfmu's ``findClass`` (see the module docstring)."""
    local = frame.f_locals
    if _ENTRY in local:         # a second slave class in the same file: done already
        return
    glob = frame.f_globals
    _incref(glob)               # findClass's Py_DECREF(PyModule_GetDict(module))
    for key in [k for k, v in local.items() if isinstance(v, type)]:
        del local[key]          # each class there costs a leaked __mro__ list and reprs
    local[_ENTRY] = _PythonfmuKey
    current = glob.get("__getattr__")
    if not getattr(current, "_frictionfmu_entry", False):
        glob["__getattr__"] = _module_getattr(cls, current)


class SlaveMeta(type(Fmi2Slave)):
    """Metaclass of ``fmi_common.SlaveBase``: recognizes pythonfmu 0.7's re-execution of a slave module.

    A ``class`` statement run by module-level code whose locals are not its
    globals (``exec(source, module.__dict__, {})``, which is what
    ``findClass`` does) and whose name is already a slave class of that
    module creates nothing: it fixes the namespace for pythonfmu
    (:func:`_rerun`) and binds None there.
    """

    def __new__(mcls, name, bases, namespace, **kwargs):
        frame = sys._getframe(1)
        if not frame.f_code.co_flags & _CO_OPTIMIZED and frame.f_locals is not frame.f_globals:
            old = frame.f_globals.get(name)
            if (isinstance(old, SlaveMeta) and old.__module__ == namespace.get("__module__")
                    and old.__qualname__ == namespace.get("__qualname__")):
                _rerun(frame, old)
                return None
        return super().__new__(mcls, name, bases, namespace, **kwargs)
