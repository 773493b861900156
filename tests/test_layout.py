"""The package's shape: small functions, kernels of few arguments, no import cycles, layers
that import only downwards, no import hook, the scene registry, and the README's layout
section."""
import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "taichi_film"
MAX_LINES = 60
#: the layers, lowest first: a module may import its own layer and the ones before it
#: (render and model are independent: rendering never imports the model)
LAYERS = {"model": {"model"}, "render": {"render"}, "analysis": {"analysis", "model", "render"},
          "materials": {"materials", "model"}, "io": {"io", "model"},
          "studies": {"studies", "analysis", "model", "render"},
          "runs": {"runs", "studies", "materials", "io", "analysis", "model", "render"},
          "presets": {"presets", "runs", "studies", "materials", "io", "analysis", "model", "render"}}


def modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = path.relative_to(ROOT).with_suffix("").parts
        yield ".".join(parts[:-1] if parts[-1] == "__init__" else parts), path


def is_kernel(node) -> bool:
    """@ti.kernel or @ti.func: Taichi code, which the line rule leaves alone."""
    return any(ast.unparse(d).split("(")[0] in ("ti.kernel", "ti.func") for d in node.decorator_list)


def own_lines(node) -> int:
    """A function's lines, not counting the kernels defined inside it (a kernel factory)."""
    nested = sum(n.end_lineno - min([n.lineno] + [d.lineno for d in n.decorator_list]) + 1 for n in ast.walk(node)
                 if n is not node and isinstance(n, ast.FunctionDef) and is_kernel(n))
    return node.end_lineno - node.lineno + 1 - nested


def is_module(dotted: str) -> bool:
    path = PACKAGE.parent / dotted.replace(".", "/")
    return path.with_suffix(".py").exists() or (path / "__init__.py").exists()


def imports(name: str, path: Path) -> set[str]:
    """The taichi_film modules that module ``name`` imports, anywhere in it (late imports included)."""
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = ".".join(base[:len(base) - node.level + 1] + ([node.module] if node.module else []))
            else:
                base = node.module or ""
            targets = [base] + [f"{base}.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        else:
            continue
        found |= {t for t in targets if t.startswith("taichi_film") and is_module(t)}
    found.discard(name)
    return found


def test_no_function_is_over_sixty_lines():
    long = []
    for name, path in modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and not is_kernel(node) and own_lines(node) > MAX_LINES:
                long.append(f"{name}.{node.name}: {own_lines(node)} lines")
    assert not long, long


def test_the_line_rule_counts_what_it_should():
    """The rule itself: a 61-line function fails it, a kernel factory counts only its own lines."""
    body = "\n".join(f"    x{i} = {i}" for i in range(60))
    plain = ast.parse(f"def f():\n{body}\n").body[0]
    kernel_body = "\n".join("    " + line for line in body.splitlines())
    factory = ast.parse(f"def g():\n    @ti.kernel\n    def k():\n{kernel_body}\n    return k\n").body[0]
    assert own_lines(plain) == 61 and own_lines(factory) == 2 and is_kernel(factory.body[0])


def test_no_import_cycle():
    graph = {name: imports(name, path) for name, path in modules()}
    # ``from . import sibling`` names the package itself beside the sibling: a module's edge to
    # its own ancestor package is that, not a dependency on the package's __init__ (a
    # package's __init__ importing its submodules stays an edge: a module that imports the
    # package and is imported by one of its submodules is a real cycle)
    graph = {n: {d for d in deps if not n.startswith(d + ".")} for n, deps in graph.items()}
    state, cycles = {}, []

    def visit(node, stack):
        state[node] = "open"
        for dep in graph.get(node, ()):
            if state.get(dep) == "open":
                cycles.append(stack[stack.index(dep):] + [dep])
            elif dep not in state:
                visit(dep, stack + [dep])
        state[node] = "done"

    for node in graph:
        if node not in state:
            visit(node, [node])
    assert not cycles, cycles


def test_each_layer_imports_only_the_layers_below_it():
    wrong = []
    for name, path in modules():
        layer = name.split(".")[1] if "." in name else None
        if layer not in LAYERS:
            continue  # the package root and cli may import anything
        for dep in imports(name, path):
            dep_layer = dep.split(".")[1] if "." in dep else "taichi_film"
            if dep_layer not in LAYERS[layer] and dep != "taichi_film":
                wrong.append(f"{name} imports {dep}")
            if dep == "taichi_film" and layer == "model":
                wrong.append(f"{name} imports the package root")
    assert not wrong, wrong


def test_importing_the_package_changes_nothing_but_sys_modules():
    """No import hook, only the public names at the top (the layers are imported by their own
    paths), and no Taichi until a simulation or a parser that needs the backend is made
    (``taichi-film list`` starts none)."""
    import subprocess
    import sys

    code = ("import sys; before = list(sys.meta_path); import taichi_film as tf; "
            "assert sys.meta_path == before, sys.meta_path; "
            "import importlib.util; assert importlib.util.find_spec('taichi_film.simulation') is None; "
            "import taichi_film.cli, taichi_film.presets, taichi_film.runs.flags; "
            "assert 'taichi' not in sys.modules, 'importing the command line started Taichi'; "
            "assert tf.Simulation is __import__('taichi_film.model.simulation', fromlist=['x']).Simulation")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    import taichi_film as tf
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        tf.nonsense


#: The most arguments a kernel takes.  A kernel reads its fields through the objects that hold
#: them (a field set, the lane fields, a law's fields: one ``ti.template()`` each) and its numbers
#: as a few structs (the film's constants, the law's, a launch's), so four to six arguments carry
#: everything; the lane step took 37 when each field and number was an argument of its own.
#: Eight leaves room for one more object and one more number, not for a field list to grow back.
MAX_KERNEL_ARGS = 8


def kernel_arguments():
    for name, path in modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef) and any(ast.unparse(d) == "ti.kernel" for d in node.decorator_list):
                yield f"{name}.{node.name}", len(node.args.args)


def test_no_kernel_takes_more_than_eight_arguments():
    found = dict(kernel_arguments())
    assert "taichi_film.model.lanes.kernels.steps" in found and len(found) > 10  # the rule sees the kernels
    wide = {name: n for name, n in found.items() if n > MAX_KERNEL_ARGS}
    assert not wide, wide


def test_every_scene_script_is_a_preset_and_says_what_its_scene_says():
    from taichi_film.presets import PRESETS, scene

    scripts = {p.stem for p in (ROOT / "scenes").glob("*.py")}
    assert scripts == set(PRESETS)
    for name, preset in PRESETS.items():
        text = (ROOT / "scenes" / f"{name}.py").read_text()
        code = [line for line in text.split('"""')[2].splitlines() if line.strip() and not line.startswith("#")]
        assert len(code) <= 4, (name, code)  # an import, SCENE, the if and the call
        assert f'"{name}"' in text or f"presets.{name} import main" in text, name
        if preset.kind != "study":
            s = scene(name)
            assert (s.name, s.figure) == (name, preset.figure), name
        if preset.kind == "delamination":
            assert scene(name).description == preset.summary, name


def test_readme_layout_section_matches_the_tree():
    """Every module the README's layout block names exists, and every module of the
    package is named there."""
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Layout\n.*?```\n(.*?)```", text, re.S)
    assert block, "README has a '## Layout' section with a code block"
    named, stack = set(), []  # stack: (indent, folder) of the folders above this line
    for line in block.group(1).splitlines():
        entry = re.split(r"\s{2,}", line.strip())[0]  # the names; two spaces, then what they are
        if not entry:
            continue
        indent = len(line) - len(line.lstrip())
        while stack and stack[-1][0] >= indent:
            stack.pop()
        base = stack[-1][1] if stack else ""
        if entry.endswith("/"):
            stack.append((indent, base + entry))
        else:
            named |= {base + n.strip() for n in entry.split(",") if n.strip().endswith(".py")}
    named = {n for n in named if not n.endswith("__init__.py")}
    actual = {str(p.relative_to(ROOT)) for p in PACKAGE.rglob("*.py") if p.name != "__init__.py"}
    actual |= {str(p.relative_to(ROOT)) for p in (ROOT / "scenes").glob("*.py")}
    assert named == actual, (sorted(named - actual), sorted(actual - named))
