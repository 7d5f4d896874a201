"""docs/scenes.md, the scene-key reference, from the schema in sph/scene.py.

    python docs/scripts/scene_reference.py [--check]

The page is the module's layout block (every key, its default and its allowed
values) with the rules that follow it; --check exits 1 when the page on disk is not
what the schema gives (tests/test_docs.py runs it).
"""
import argparse
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))  # this checkout's sph, whatever is installed
from sph import scene  # noqa: E402

PAGE = ROOT / "docs" / "scenes.md"


def layout():
    """The docstring's layout block and the paragraphs after it."""
    doc = scene.__doc__
    start = doc.index("Scene file layout and defaults")
    block = doc[start:].split("::\n", 1)[1]
    lines, rest = [], []
    for i, line in enumerate(block.splitlines()):
        if line and not line.startswith("    "):
            rest = block.splitlines()[i:]
            break
        lines.append(line[4:])
    return "\n".join(lines).strip("\n"), "\n".join(rest).strip()


def page():
    keys, rules = layout()
    return "\n".join([
        "# Scene keys",
        "",
        "Every key of a scene file, its default and its allowed values. A scene that breaks",
        "a rule is refused before any work, with one line that names the key (`sph run`",
        "exits with status 2). `--set section.key=value` overrides any key from the command",
        "line, the value read as TOML. Generated from `sph/scene.py` by",
        "`python docs/scripts/scene_reference.py`; docs/getting_started.md shows how to write",
        "a scene.",
        "",
        "```toml",
        keys,
        "```",
        "",
        rules,
        "",
    ])


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare with the page on disk")
    args = ap.parse_args()
    text = page()
    if args.check:
        if PAGE.read_text() != text:
            print(f"{PAGE} is not what sph/scene.py gives: run python docs/scripts/scene_reference.py",
                  file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(text)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
