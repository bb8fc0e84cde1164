"""Helpers of the command-line tests (imported by them; the fixtures are in conftest)."""

# The first bytes of a PNG file: what a user passes by mistake for a text file.
PNG = (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR\x00\x00\x00\x10\x00\x00\x00\x10\x08\x06\x00"
       b"\x00\x00\x1f\xf3\xffa\x00\x00\x00\x19tEXtSoftware\x00Adobe ImageReady")


def files(folder):
    """Every file under ``folder`` (hidden temporary files included), as names."""
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file())
