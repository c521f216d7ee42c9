"""fmu_src/shipping.py: the import closure of a slave, on small synthetic trees.

Reference values: the modules each synthetic tree's slave needs, written out
by hand (absolute, relative, function-local and ``from package import
module`` imports; ``if TYPE_CHECKING`` imports never run).
"""

from __future__ import annotations

import importlib.util
import textwrap
from pathlib import Path

import pytest

from _support.fmu import ROOT


def _shipping():
    spec = importlib.util.spec_from_file_location("_test_shipping", ROOT / "fmu_src" / "shipping.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


shipping = _shipping()


def _tree(root: Path, files: dict) -> Path:
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text), encoding="utf-8")
    return root


BASE = {
    "contact/__init__.py": "from .law import *\nfrom .ellipse import *\n",
    "contact/_jit.py": "import numba\n",
    "contact/_law_kernels.py": "from ._jit import kernel\n",
    "contact/_ellipse_kernels.py": "from ._jit import kernel\nfrom ._law_kernels import x\n",
    "contact/_validation.py": "import math\n",
    "contact/law.py": """
        from typing import TYPE_CHECKING
        from . import _law_kernels
        from ._validation import check
        if TYPE_CHECKING:
            from .ellipse import Ellipse
        def f():
            from contact import _jit  # lazy: test
    """,
    "contact/ellipse.py": "from ._ellipse_kernels import y\n",
    "oscillator/__init__.py": "from .model import *\n",
    "oscillator/model/__init__.py": "from .discretize import *\n",
    "oscillator/model/discretize.py": """
        import numpy as np
        from contact._validation import check
        from ..model import helpers
        def g():
            from .helpers import h
    """,
    "oscillator/model/helpers.py": "import math\n",
    "oscillator/model/unused.py": "from contact.ellipse import Ellipse\n",
}


def test_closure_follows_every_kind_of_import(tmp_path):
    root = _tree(tmp_path, dict(BASE, **{
        "slave_c.py": "from contact.law import Contact2D\nfrom fmi_common import SlaveBase\n",
        "slave_o.py": "import numpy\nfrom oscillator.model.discretize import P\n"}))
    c = shipping.library_closure(root, root / "slave_c.py")
    assert list(c) == ["contact._jit", "contact._law_kernels", "contact._validation", "contact.law"]
    assert c["contact.law"] == root / "contact" / "law.py"
    o = shipping.library_closure(root, root / "slave_o.py")
    assert list(o) == ["contact._validation", "oscillator.model.discretize", "oscillator.model.helpers"]
    assert shipping.package_inits(o).keys() == {"contact/__init__.py", "oscillator/__init__.py",
                                                "oscillator/model/__init__.py"}


def test_infrastructure_follows_the_fmu_src_imports(tmp_path):
    """The fmu_src modules of a slave: its top-level imports, then theirs (relative inside the
    private package, absolute outside it); their library imports join the closure."""
    root = _tree(tmp_path, dict(BASE, **{
        "fmu_src/fmi_common.py": """
            if __package__:
                from .pythonfmu import Fmi2Slave
                from .refs import Meta
            else:
                from pythonfmu import Fmi2Slave
        """,
        "fmu_src/refs.py": "import ctypes\n",
        "fmu_src/base.py": """
            import numpy as np
            from contact._validation import check
            if __package__:
                from .fmi_common import SlaveBase
            else:
                from fmi_common import SlaveBase
        """,
        "fmu_src/unused.py": "from contact.ellipse import Ellipse\n",
        "slave.py": "from base import Base\nfrom fmi_common import with_starts\nfrom contact._jit import kernel\n"}))
    infra = shipping.infrastructure(root, root / "slave.py")
    assert infra == {name: root / "fmu_src" / f"{name}.py" for name in ("base", "fmi_common", "refs")}
    assert list(infra) == ["base", "fmi_common", "refs"]
    assert list(shipping.library_closure(root, root / "slave.py")) == ["contact._jit", "contact._validation"]


def test_a_moved_module_is_followed(tmp_path):
    """The slave imports the same name; its module moved and now imports another one."""
    root = _tree(tmp_path, dict(BASE, **{
        "contact/law.py": "from ._new_home import segment\n",
        "contact/_new_home.py": "from ._jit import kernel\n",
        "slave.py": "from contact.law import Contact2D\n"}))
    assert list(shipping.library_closure(root, root / "slave.py")) == [
        "contact._jit", "contact._new_home", "contact.law"]


@pytest.mark.parametrize("text, match", [
    ("from contact import Contact2D\n", "package 'contact'"),
    ("from contact.missing import x\n", "does not exist"),
    ("from oscillator.model import discretize, Something\n", "package 'oscillator.model'"),
])
def test_unshippable_imports_are_refused(tmp_path, text, match):
    root = _tree(tmp_path, dict(BASE, **{"slave.py": text}))
    with pytest.raises(shipping.ShippingError, match=match):
        shipping.library_closure(root, root / "slave.py")


def test_rewrite_imports():
    text = "from contact.law import A\n    from contact import _jit\nfrom contacts import b\n"
    out = shipping.rewrite_imports(text, "_p", "x.py")
    assert out == "from _p.contact.law import A\n    from _p.contact import _jit\nfrom contacts import b\n"
    with pytest.raises(shipping.ShippingError, match="plain"):
        shipping.rewrite_imports("import contact.law\n", "_p", "x.py")
