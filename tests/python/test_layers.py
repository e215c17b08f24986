"""The house's floors (docs/architecture.md) as a test: each C++ folder
includes only the folders below it, and no header includes itself through
others. A new include that points upwards, or a circle, fails here with the
file and the line, before it hardens into the design."""
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# Each room and the rooms it may include (itself always allowed).
BELOW = {
    "core/util": set(),
    "core/physics": {"core/util"},
    "core/scene": {"core/util", "core/physics"},
    "core": {"core/util", "core/physics", "core/scene"},
    "narrowbeam/theory": {"core"},
    "narrowbeam/psi": {"core", "narrowbeam/theory"},
    "narrowbeam/render": {"core", "narrowbeam/theory", "narrowbeam/psi"},
    "narrowbeam": {"core", "narrowbeam/theory", "narrowbeam/psi", "narrowbeam/render"},
    "pathtracer": {"core"},
    "photon_count": {"core"},
    "compare": {"core", "pathtracer", "photon_count", "narrowbeam"},
}
# A room names its sub-rooms too: "core" stands for every core room.
SUB = {"core": ["core/util", "core/physics", "core/scene"],
       "narrowbeam": ["narrowbeam/theory", "narrowbeam/psi", "narrowbeam/render"]}

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.M)


def room_of(path: Path) -> str | None:
    rel = path.relative_to(ROOT).as_posix()
    best = None
    for room in BELOW:
        if rel.startswith(room + "/") and (best is None or len(room) > len(best)):
            best = room
    return best


def allowed(room: str) -> set[str]:
    out = {room}
    for r in BELOW[room]:
        out.add(r)
        out.update(SUB.get(r, []))
    if room in SUB:  # a folder's top may use its own sub-rooms
        out.update(SUB[room])
    return out


def resolve(inc: str, src: Path) -> Path | None:
    top = src.relative_to(ROOT).parts[0]
    for base in (src.parent, ROOT, ROOT / top):
        p = (base / inc).resolve()
        if p.is_file() and ROOT in p.parents:
            return p
    return None  # generated or system header


def sources() -> list[Path]:
    return sorted({p for room in BELOW for p in (ROOT / room).rglob("*")
                   if p.suffix in (".h", ".cpp") and p.is_file()})


def edges():
    for src in sources():
        text = src.read_text(encoding="utf-8")
        for m in INCLUDE.finditer(text):
            dst = resolve(m.group(1), src)
            if dst is not None:
                line = text.count("\n", 0, m.start()) + 1
                yield src, dst, line


def test_rooms_cover_the_cpp_folders():
    # A new C++ folder must be given its place in the floors above.
    for d in ("core", "pathtracer", "photon_count", "narrowbeam", "compare"):
        for p in (ROOT / d).rglob("*"):
            if p.suffix in (".h", ".cpp"):
                assert room_of(p) is not None, p


def test_no_include_points_upwards():
    bad = []
    for src, dst, line in edges():
        a, b = room_of(src), room_of(dst)
        if b is not None and b not in allowed(a):
            bad.append(f"{src.relative_to(ROOT)}:{line} ({a}) includes {dst.relative_to(ROOT)} ({b})")
    assert not bad, "\n".join(bad)


def test_no_include_circle():
    graph: dict[Path, set[Path]] = {}
    for src, dst, _ in edges():
        graph.setdefault(src, set()).add(dst)
    state: dict[Path, int] = {}  # 1 = on the stack, 2 = done

    def visit(n: Path, stack: list[Path]):
        state[n] = 1
        for m in graph.get(n, ()):
            if state.get(m) == 1:
                cyc = stack[stack.index(m):] + [m] if m in stack else [n, m]
                raise AssertionError("include circle: " + " -> ".join(str(p.relative_to(ROOT)) for p in cyc))
            if m not in state:
                visit(m, stack + [m])
        state[n] = 2

    for n in list(graph):
        if n not in state:
            visit(n, [n])


def test_the_rule_can_fail():
    # The checker itself: an upward include is seen.
    assert "core/scene" not in allowed("core/util")
    assert "compare" not in allowed("pathtracer")
    assert "narrowbeam/render" not in allowed("narrowbeam/psi")
