"""Write docs/explorer.png, the README's picture of the case explorer.

The same flow as the browser test (tests/test_explorer_browser.py: a real ``squeal serve``,
Debian's headless Chromium, the preset meehan2020 at 0.16 rad, its sweep and a simulation):
the test is run with its artefacts in a temporary directory, and its screenshot is copied.

    .venv/bin/python tools/explorer_screenshot.py [--output docs/explorer.png]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(argv: list[str] | None = None) -> int:
    """Run the browser test and keep its screenshot; the test's status otherwise."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--output", type=Path, default=ROOT / "docs" / "explorer.png")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="explorer-") as tmp:
        # A missing browser must be an error here, not a skipped test and an old picture.
        env = {**os.environ, "SQUEAL_TEST_ARTIFACTS": tmp, "SQUEAL_TEST_BROWSER": "required"}
        test = ROOT / "tests" / "test_explorer_browser.py"
        run = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(test)],
            cwd=ROOT,
            env=env,
            check=False,
        )
        if run.returncode != 0:
            print(
                f"explorer_screenshot: the browser test failed ({run.returncode})", file=sys.stderr
            )
            return run.returncode
        args.output.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(Path(tmp) / "explorer.png", args.output)
    print(args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
