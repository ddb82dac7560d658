"""Write docs/file-formats.md, the format reference of every file kind, from jsbadapt/schemas.py.

    python scripts/file_formats.py
"""

from pathlib import Path

from jsbadapt.schemas import format_reference

if __name__ == "__main__":
    out = Path(__file__).resolve().parent.parent / "docs" / "file-formats.md"
    out.write_text(format_reference() + "\n")
    print(f"wrote {out}")
