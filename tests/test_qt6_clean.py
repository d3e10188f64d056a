"""The plugin stays Qt 6-clean (QGIS 4): a static check of every plugin file.

Our own implementation of the rules that QGIS's PyQt5 → PyQt6 migration script applies, as a
check instead of a rewrite (pure ``ast``: runs in both environments, no PyQt needed):

========  ==============================================================================
rule      what it refuses (and what to write instead)
========  ==============================================================================
IMPORT    ``import PyQt5`` / ``from PyQt5.QtCore import …`` (also PyQt6, PySide, sip):
          import from ``qgis.PyQt``
EXEC      ``.exec_()`` / ``.print_()``: ``.exec()``
QVARIANT  ``QVariant.Int``, ``QVariant.Double``… as types: ``QMetaType.Type.Int``, or
          ``diphorm_qgis.compat.make_field`` (QGIS < 3.38 still takes QVariant types)
ENUM      an enum member read off its class: ``Qt.AlignLeft``, ``QMessageBox.Yes``,
          ``Qgis.Warning``, ``QgsProcessing.TypeVectorPoint``: write the enum's name,
          ``Qt.AlignmentFlag.AlignLeft``, ``Qgis.MessageLevel.Warning``, or a constant of
          ``diphorm_qgis.compat``
MOVED     ``QAction``, ``QActionGroup``, ``QShortcut``, ``QUndoCommand``,
          ``QFileSystemModel`` imported from ``QtWidgets`` (Qt 6 has them in ``QtGui``)
          outside a ``try: … except ImportError`` fallback
REMOVED   classes Qt 6 dropped: ``QRegExp``, ``QRegExpValidator``, ``QDesktopWidget``,
          ``QGLWidget``, ``QStringRef``, ``QTextCodec``
========  ==============================================================================

An ENUM finding is an ``Class.Name`` read (not called: ``QgsRuleBasedRenderer.Rule(…)`` builds
a nested class) where ``Class`` comes from ``qgis.core``, ``qgis.gui`` or ``qgis.PyQt`` and
``Name`` is CamelCase — unless it is handed to ``getattr``/``isinstance``/``hasattr``, which take
the enum type itself (ALL_CAPS names such as ``QgsProcessing.TEMPORARY_OUTPUT`` are
constants).
"""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PLUGIN_FILES = sorted([ROOT / "__init__.py", *(ROOT / "processing_algs").rglob("*.py"),
                       *(ROOT / "diphorm_qgis").rglob("*.py")])

QT_BINDINGS = ("PyQt5", "PyQt6", "PySide2", "PySide6", "sip")
QGIS_MODULES = ("qgis.core", "qgis.gui", "qgis.PyQt")
QVARIANT_TYPES = {"Invalid", "Bool", "Int", "UInt", "LongLong", "ULongLong", "Double", "Char",
                  "Map", "List", "String", "StringList", "ByteArray", "Date", "Time",
                  "DateTime", "Type"}
MOVED_TO_QTGUI = {"QAction", "QActionGroup", "QShortcut", "QUndoCommand", "QFileSystemModel"}
REMOVED = {"QRegExp", "QRegExpValidator", "QDesktopWidget", "QGLWidget", "QStringRef",
           "QTextCodec"}
#: nested classes read without a call (annotations, isinstance)
NESTED_CLASSES = {"Rule", "LayerDetails"}


def _from_qgis(module: str | None) -> bool:
    return bool(module) and any(module == m or module.startswith(m + ".") for m in QGIS_MODULES)


def _chain(node: ast.AST) -> list[str] | None:
    """``a.b.c`` → ['a', 'b', 'c']; None if the expression is not names and attributes."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if not isinstance(node, ast.Name):
        return None
    return [node.id, *reversed(parts)]


def _enum_like(name: str) -> bool:
    return name[:1].isupper() and not name.isupper() and name not in NESTED_CLASSES


def check_source(source: str, filename: str = "<string>") -> list[tuple[int, str, str]]:
    """Findings ``(line, rule, message)`` of one Python source."""
    tree = ast.parse(source, filename)
    parents = {child: node for node in ast.walk(tree) for child in ast.iter_child_nodes(node)}
    classes: set[str] = set()  # names bound to a Qt / QGIS class
    modules: set[str] = set()  # names bound to a Qt / QGIS module (QtCore, qgis.core as x)
    found = []

    def in_import_fallback(node) -> bool:
        while node in parents:
            node = parents[node]
            if isinstance(node, ast.Try):
                for handler in node.handlers:
                    names = _chain(handler.type) if handler.type is not None else None
                    if names and names[-1] in ("ImportError", "ModuleNotFoundError"):
                        return True
        return False

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in QT_BINDINGS:
                    found.append((node.lineno, "IMPORT", f"import {alias.name}: use qgis.PyQt"))
                elif _from_qgis(alias.name):
                    modules.add(alias.asname or alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            if mod.split(".")[0] in QT_BINDINGS:
                found.append((node.lineno, "IMPORT", f"from {mod} import …: use qgis.PyQt"))
                continue
            if not _from_qgis(mod) and mod != "qgis":
                continue
            for alias in node.names:
                bound = alias.asname or alias.name
                if mod in ("qgis", "qgis.PyQt"):
                    modules.add(bound)
                else:
                    classes.add(bound)
                if alias.name in REMOVED:
                    found.append((node.lineno, "REMOVED", f"{alias.name} does not exist in Qt 6"))
                if (mod.endswith("QtWidgets") and alias.name in MOVED_TO_QTGUI
                        and not in_import_fallback(node)):
                    found.append((node.lineno, "MOVED", f"{alias.name} is in QtGui in Qt 6: "
                                  "import it in a try/except ImportError fallback"))

    for node in ast.walk(tree):
        if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                and node.func.attr in ("exec_", "print_")):
            found.append((node.lineno, "EXEC", f".{node.func.attr}(): use "
                          f".{node.func.attr[:-1]}()"))
        if not isinstance(node, ast.Attribute) or isinstance(parents.get(node), ast.Attribute):
            continue  # judge each a.b.c chain once, at its outermost attribute
        chain = _chain(node)
        if not chain:
            continue
        if chain[0] in classes:
            cls, rest = chain[0], chain[1:]
        elif chain[0] in modules and len(chain) > 1:
            cls, rest = chain[1], chain[2:]
        else:
            continue
        if cls in REMOVED:
            found.append((node.lineno, "REMOVED", f"{cls} does not exist in Qt 6"))
        if cls == "QVariant" and rest and rest[0] in QVARIANT_TYPES:
            found.append((node.lineno, "QVARIANT", f"QVariant.{rest[0]}: use QMetaType.Type "
                          "(or diphorm_qgis.compat.make_field)"))
            continue
        parent = parents.get(node)
        called = isinstance(parent, ast.Call) and parent.func is node
        # getattr(QMetaType.Type, name) / isinstance(x, Qgis.MessageLevel): the enum type itself
        typed = (isinstance(parent, ast.Call) and isinstance(parent.func, ast.Name)
                 and parent.func.id in ("getattr", "isinstance", "hasattr"))
        if len(rest) == 1 and _enum_like(rest[0]) and not (called or typed):
            found.append((node.lineno, "ENUM", f"{cls}.{rest[0]}: unscoped enum, write "
                          f"{cls}.<EnumName>.{rest[0]} (or a diphorm_qgis.compat constant)"))
    return sorted(set(found))


BAD = '''
from PyQt5.QtCore import Qt
import PyQt5.QtGui
from qgis.PyQt.QtCore import QVariant, QRegExp
from qgis.PyQt.QtWidgets import QAction, QMessageBox
from qgis.PyQt import QtCore
from qgis.core import Qgis, QgsField, QgsProcessing, QgsProcessingParameterNumber

def f(dialog, bar):
    dialog.exec_()
    bar.pushMessage("x", "y", level=Qgis.Warning)
    QgsField("mag_mm", QVariant.Double)
    align = QtCore.Qt.AlignLeft
    answer = QMessageBox.Yes
    kind = QgsProcessing.TypeVectorPoint
    number = QgsProcessingParameterNumber.Integer
'''

GOOD = '''
from qgis.PyQt.QtCore import Qt, QMetaType
from qgis.PyQt.QtWidgets import QMessageBox
from qgis.core import Qgis, QgsField, QgsProcessing, QgsProcessingContext, QgsRuleBasedRenderer
try:
    from qgis.PyQt.QtGui import QAction
except ImportError:
    from qgis.PyQt.QtWidgets import QAction

def f(dialog, bar, context):
    dialog.exec()
    bar.pushMessage("x", "y", level=Qgis.MessageLevel.Warning)
    QgsField("mag_mm", QMetaType.Type.Double)
    align = Qt.AlignmentFlag.AlignLeft
    answer = QMessageBox.StandardButton.Yes
    out = QgsProcessing.TEMPORARY_OUTPUT
    details = QgsProcessingContext.LayerDetails("n", None, "o")
    rule = QgsRuleBasedRenderer.Rule(None)
    registry = QgsApplication.processingRegistry()
    double = getattr(QMetaType.Type, "Double")
'''


def test_the_check_catches_every_rule_on_bad_code():
    findings = check_source(BAD)
    rules = [rule for _, rule, _ in findings]
    assert set(rules) == {"IMPORT", "EXEC", "QVARIANT", "ENUM", "MOVED", "REMOVED"}
    lines = {line for line, rule, _ in findings if rule == "ENUM"}
    # Qgis.Warning, QtCore.Qt.AlignLeft, QMessageBox.Yes, TypeVectorPoint, Integer
    assert lines == {11, 13, 14, 15, 16}, findings
    assert rules.count("IMPORT") == 2


def test_the_check_accepts_the_qt6_spellings():
    assert check_source(GOOD) == []


def test_every_plugin_file_is_qt6_clean():
    assert len(PLUGIN_FILES) >= 10  # the plugin, its provider and algorithms
    problems = [f"{path.relative_to(ROOT)}:{line}: {rule}: {msg}"
                for path in PLUGIN_FILES
                for line, rule, msg in check_source(path.read_text(encoding="utf-8"), str(path))]
    assert problems == [], "\n".join(problems)


def test_metadata_declares_qt6_and_qgis4():
    import configparser

    cp = configparser.ConfigParser(interpolation=None)
    cp.optionxform = str
    cp.read(ROOT / "metadata.txt", encoding="utf-8")
    meta = cp["general"]
    assert meta["supportsQt6"].strip().lower() == "yes"
    assert meta["qgisMinimumVersion"].strip() == "3.22"
    assert meta["qgisMaximumVersion"].strip() == "4.99"
