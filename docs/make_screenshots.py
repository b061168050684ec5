"""Screenshots of the dashboard for the README: a real ``hipwear serve`` on a free port with a
temp data dir, the paper's case at a small mesh, chromium at 1280x800 (the browser tests'
set-up, tests/browser/conftest.py).

    .venv/bin/python docs/make_screenshots.py [--all DIR]

writes docs/img/dashboard-job.png (the job page: charts, 3D cup, flat map); ``--all DIR`` also
writes the list, submit, compare and sweep pages into DIR, to look at.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from tests.browser.conftest import CHROMIUM, CHROMIUM_ARGS, Service  # noqa: E402

OUT = ROOT / "docs" / "img" / "dashboard-job.png"
PAPER_SMALL = {
    "name": "paper's case, 1 Mc, 1500 nodes",
    "mesh": {"bearing_nodes": 1500},
    "schedule": {"cycles": 1000000, "update_interval_cycles": 100000},
}

FIG9_BASE = {
    "mesh": {"bearing_nodes": 400},
    "schedule": {"cycles": 1000000, "update_interval_cycles": 250000, "creep": False},
}
FIG9_GRID = {
    "bearing.radial_clearance_mm": [0.02, 0.04, 0.08, 0.16],
    "bearing.head_diameter_mm": [22, 28, 36],
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--all", metavar="DIR", type=Path, help="also shoot the other views")
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        svc = Service(Path(tmp), HIPWEAR_WORKERS="2").wait_up()
        try:
            job = svc.submit(PAPER_SMALL)
            other = svc.submit(
                {
                    **PAPER_SMALL,
                    "name": "no creep, c = 0.1 mm",
                    "bearing": {"radial_clearance_mm": 0.1},
                    "schedule": {**PAPER_SMALL["schedule"], "creep": False},
                }
            )
            with svc.client() as c:
                sweep = c.post(
                    "/sweeps",
                    json={"name": "Fig. 9 at a small mesh", "base": FIG9_BASE, "grid": FIG9_GRID},
                ).json()["id"]
            svc.wait_final(job, 300)
            svc.wait_final(other, 300)
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
                page = browser.new_page(viewport={"width": 1280, "height": 800})
                page.goto(f"{svc.url}/ui/jobs/{job}")
                page.wait_for_selector("#cup3d canvas")
                page.wait_for_timeout(500)
                OUT.parent.mkdir(parents=True, exist_ok=True)
                page.screenshot(path=str(OUT), full_page=True)
                print(f"wrote {OUT}")
                if args.all:
                    args.all.mkdir(parents=True, exist_ok=True)
                    for name, path, ready in [
                        ("list", "/", "#jobs tbody tr[data-job]"),
                        ("submit", "/ui/submit", "#job-form"),
                        ("compare", f"/ui/compare?ids={job},{other}", "#compare-charts .chart"),
                    ]:
                        page.goto(svc.url + path)
                        page.wait_for_selector(ready)
                        page.wait_for_timeout(300)
                        page.screenshot(path=str(args.all / f"{name}.png"), full_page=True)
                    with svc.client() as c:
                        for p in c.get(f"/sweeps/{sweep}").json()["points"]:
                            svc.wait_final(p["job_id"], 300)
                    page.goto(f"{svc.url}/ui/sweeps/{sweep}")
                    page.wait_for_selector("#sweep-chart .chart")
                    page.wait_for_timeout(300)
                    page.screenshot(path=str(args.all / "sweep.png"), full_page=True)
                    print(f"wrote {args.all}/*.png")
                browser.close()
        finally:
            svc.close()


if __name__ == "__main__":
    main()
