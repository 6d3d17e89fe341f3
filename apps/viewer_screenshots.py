"""Screenshot the live viewer in headless Chromium (the docs/viewer_*.png images).

    python apps/viewer_screenshots.py                    # drop_impact and shock_tube into docs/
    python apps/viewer_screenshots.py --scene drop_impact --set n_radius=20 --out /tmp/x.png --field speed

Runs the scene in a ViewerViser until its end time (where the viewer pauses), opens the page in
Debian's /usr/bin/chromium through Playwright (SwiftShader WebGL, no GPU needed) and saves a PNG.
"""

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from warp_csph import scenes  # noqa: E402
from warp_csph.viewer import ViewerViser  # noqa: E402

DOCS = Path(__file__).resolve().parent.parent / "docs"
DEFAULTS = [("drop_impact", [], "speed", "turbo", False, DOCS / "viewer_drop_impact.png"),
            ("shock_tube", [], "rho", "viridis", True, DOCS / "viewer_shock_tube.png")]


def shoot(scene, sets, field, cmap, profile, out, device="cpu", width=1400, height=1150):
    from playwright.sync_api import sync_playwright

    entry = scenes.get(scene)
    v = ViewerViser.from_scene(scene, scenes.parse_overrides(entry.params, sets), device=device, port=0,
                               verbose=False)
    v.profile = profile
    v.set_color(field=field, colormap=cmap)
    v.start()
    try:
        while v.playing and v.error is None:  # the viewer pauses at the scene's end time
            time.sleep(0.05)
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path="/usr/bin/chromium", headless=True,
                                        args=["--no-sandbox", "--enable-unsafe-swiftshader"])
            page = browser.new_page(viewport={"width": width, "height": height})
            page.goto(v.url)
            for _ in range(400):
                if v.server.get_clients():
                    break
                page.wait_for_timeout(50)
            page.wait_for_timeout(4000)  # SwiftShader draws the cloud and the uPlot
            try:  # close the "software WebGL" notice: it covers part of the view
                page.locator(".mantine-Notification-closeButton").first.click(timeout=2000)
                page.wait_for_timeout(500)
            except Exception:
                pass
            out.parent.mkdir(parents=True, exist_ok=True)
            page.screenshot(path=str(out))
            browser.close()
        print(f"{scene}: t = {v.sim.t:.4g} s, {v.sim.step_count} steps, {v.sim.n_particles} particles -> {out}")
    finally:
        v.stop()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--field", default="rho")
    ap.add_argument("--cmap", default="viridis")
    ap.add_argument("--profile", action="store_true", help="1D: lift points by the field")
    ap.add_argument("--out", type=Path)
    ap.add_argument("--device", default="cpu")
    a = ap.parse_args()
    jobs = DEFAULTS if a.scene is None else [(a.scene, a.sets, a.field, a.cmap, a.profile,
                                              a.out or DOCS / f"viewer_{a.scene}.png")]
    for job in jobs:
        shoot(*job, device=a.device)


if __name__ == "__main__":
    main()
