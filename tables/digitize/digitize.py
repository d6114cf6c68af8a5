"""Reproducible digitizer for the figures of NASA TM-102610 (winged-cone configuration).

Method (the same for every panel, recorded per panel in a manifest JSON):

1. ``render``: pdftoppm renders the page at 300 dpi (the scan's native resolution: the PDF
   pages are 1-bit CCITT images at 300 ppi), cached under ``tables/digitize/work/``.
2. ``axes``: the plot frame and its tick marks are detected automatically inside a crop box
   (longest dark rows/columns are the frame, short perpendicular runs on it are ticks). The
   digitizing person assigns the printed tick labels to the detected tick pixels; at least two
   labelled ticks per axis are required and the least-squares calibration (linear or log10)
   reports its residual in pixels.
3. ``run``: for every curve (identified in the legend by its marker or line style) the person
   gives the abscissae of the curve's plotted points (the TM's own grid, where its markers are)
   and a rough reading of the ordinate. The tool snaps each rough reading to the scan: in a
   small window around the calibrated pixel it finds the position that maximises the dark-pixel
   count of a marker-sized box (the marker centre, or the line centre for line-only curves),
   searching only within ``snap_radius_px`` of the rough reading so that neighbouring curves are
   not taken. A point with no ink within the radius keeps the rough reading and is flagged
   ``manual``. Every point records its method, pixel position and snap shift.
4. An overlay PNG per panel (digitized points in red over the scan, with the calibrated
   grid) is written to ``tables/digitize/overlays/`` to be checked by eye.
5. ``build`` (see build.py) assembles the manifests into the long-format CSVs in ``tables/``.

Usage (from the repository root):
    python tables/digitize/digitize.py render PAGE
    python tables/digitize/digitize.py axes PAGE X0 Y0 X1 Y1     # prints frame and ticks, writes work/axes_*.png
    python tables/digitize/digitize.py grid MANIFEST              # calibrated reading grid, work/grid_*.png
    python tables/digitize/digitize.py run MANIFEST [MANIFEST...] # snap, write results + overlay
The library never needs the PDF: only this tool does.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent
PDF = (REPO.parent / "shared" / "reference" / "NASA-TM-102610-winged-cone.pdf")
WORK = HERE / "work"
OVERLAYS = HERE / "overlays"
DPI = 300


def page_png(page: int) -> Path:
    WORK.mkdir(parents=True, exist_ok=True)
    out = WORK / f"page-{page:03d}.png"
    if not out.exists():
        if not PDF.exists():
            raise FileNotFoundError(f"TM-102610 PDF not found at {PDF}")
        prefix = WORK / f"tmp-{page:03d}"
        subprocess.run(["pdftoppm", "-r", str(DPI), "-gray", "-png", "-f", str(page), "-l", str(page),
                        str(PDF), str(prefix)], check=True)
        produced = sorted(WORK.glob(f"tmp-{page:03d}*.png"))
        produced[0].rename(out)
    return out


def page_dark(page: int) -> np.ndarray:
    """Boolean ink mask of the page (True = dark)."""
    img = np.asarray(Image.open(page_png(page)).convert("L"))
    return img < 128


# ----------------------------------------------------------------------------- axes

def _runs(mask_1d: np.ndarray):
    """(start, stop) index pairs of consecutive True runs."""
    padded = np.concatenate([[False], mask_1d, [False]])
    d = np.diff(padded.astype(np.int8))
    starts = np.flatnonzero(d == 1)
    stops = np.flatnonzero(d == -1)
    return list(zip(starts, stops))


def _ticks_on_line(sub, axis, min_len, max_len, max_thick, x0, y0):
    """Ticks attached to a solid frame line: the bottom line for 'x', the left line for 'y'."""
    arr = sub if axis == "y" else sub.T[:, ::-1]  # y: rows along the line; x: flip so 'into the plot' is +
    n_lines, n_across = arr.shape
    cover = np.array([arr[:, max(c - 2, 0):c + 3].any(axis=1).mean() for c in range(n_across // 2)])
    if cover.size == 0 or cover.max() < 0.5:
        return []
    c_line = int(np.argmax(cover))
    lengths = np.zeros(n_lines, dtype=int)
    bases = np.zeros(n_lines)
    for i in range(n_lines):
        ink = np.flatnonzero(arr[i, max(c_line - 6, 0):c_line + 7])
        if ink.size == 0:
            continue
        edge = max(c_line - 6, 0) + ink.max()
        bases[i] = max(c_line - 6, 0) + ink.min()
        j = edge + 1
        while j < min(edge + max_len + 2, n_across) and arr[i, j]:
            j += 1
        lengths[i] = j - edge - 1
    ticks = []
    for a, b in _runs(lengths >= min_len):
        if b - a <= max_thick:
            centre = 0.5 * (a + b - 1)
            base = float(np.mean(bases[a:b]))
            if axis == "y":
                ticks.append((centre + y0, int(lengths[a:b].max()), base + x0))
            else:
                ticks.append((centre + x0, int(lengths[a:b].max()), (sub.shape[0] - 1 - base) + y0))
    return ticks


def detect_ticks(dark: np.ndarray, crop, min_len=7, max_len=45, max_thick=7):
    """Tick marks of the x axis (bottom) and y axis (left) inside crop.

    The scan loses parts of the frame lines, so the axes are found from their ticks: small
    connected ink components that are thin and short (vertical ones for x, horizontal ones for
    y), the largest group of them sharing one row (x axis) or one column (y axis).
    Returns (x_ticks, y_ticks, skew) with ticks as (centre_px, length_px, base_px) and skew the
    fitted slopes (dy/dx of the x-axis tick row, dx/dy of the y-axis tick column).
    """
    from scipy import ndimage

    x0, y0, x1, y1 = crop
    sub = dark[y0:y1, x0:x1]
    labels, n = ndimage.label(sub)
    objs = ndimage.find_objects(labels)
    vert, horiz = [], []
    for sl in objs:
        hgt = sl[0].stop - sl[0].start
        wid = sl[1].stop - sl[1].start
        if min_len <= hgt <= max_len and wid <= max_thick:
            vert.append((0.5 * (sl[1].start + sl[1].stop - 1) + x0, hgt, sl[0].stop - 1 + y0, sl[0].start + y0))
        if min_len <= wid <= max_len and hgt <= max_thick:
            horiz.append((0.5 * (sl[0].start + sl[0].stop - 1) + y0, wid, sl[1].start + x0, sl[1].stop - 1 + x0))

    def aligned(items, key):
        if not items:
            return []
        vals = np.array([key(t) for t in items])
        best = max(range(len(items)), key=lambda i: np.sum(np.abs(vals - vals[i]) <= 6))
        return sorted([t for t, v in zip(items, vals) if abs(v - vals[best]) <= 6])

    # x-axis ticks point up from the bottom line (their lowest pixel is on the line);
    # y-axis ticks point right from the left line (their leftmost pixel is on the line)
    xt = aligned(vert, lambda t: t[2])
    yt = aligned(horiz, lambda t: t[2])
    # where the frame line survives, the ticks are attached to it: read them off the line
    xt_line = _ticks_on_line(sub, "x", min_len, max_len, max_thick, x0, y0)
    yt_line = _ticks_on_line(sub, "y", min_len, max_len, max_thick, x0, y0)
    if len(xt_line) > len(xt):
        xt = xt_line
    if len(yt_line) > len(yt):
        yt = yt_line
    skew = [0.0, 0.0]
    if len(xt) > 4:
        skew[0] = float(np.polyfit([t[0] for t in xt], [t[2] for t in xt], 1)[0])
    if len(yt) > 4:
        skew[1] = float(np.polyfit([t[0] for t in yt], [t[2] for t in yt], 1)[0])
    return ([(t[0], t[1], t[2]) for t in xt], [(t[0], t[1], t[2]) for t in yt], tuple(skew))


def cmd_axes(page: int, crop):
    dark = page_dark(page)
    xt, yt, skew = detect_ticks(dark, crop)
    print(f"x-axis ticks (index: centre_px/length_px), axis row ~{np.mean([t[2] for t in xt]) if xt else float('nan'):.0f}:")
    print("  " + ", ".join(f"{i}: {p:.1f}/{l}" for i, (p, l, _) in enumerate(xt)))
    print(f"y-axis ticks (index: centre_px/length_px), axis column ~{np.mean([t[2] for t in yt]) if yt else float('nan'):.0f}:")
    print("  " + ", ".join(f"{i}: {p:.1f}/{l}" for i, (p, l, _) in enumerate(yt)))
    print(f"skew: x-axis dy/dx = {skew[0]:.5f}, y-axis dx/dy = {skew[1]:.5f}")
    x0, y0, x1, y1 = crop
    img = Image.open(page_png(page)).convert("RGB").crop(crop)
    draw = ImageDraw.Draw(img)
    for i, (p, l, base) in enumerate(xt):
        draw.line([(p - x0, 0), (p - x0, y1 - y0)], fill=(0, 120, 255) if l > 15 else (170, 210, 255))
        draw.text((p - x0 + 2, base - y0 + 8 + 14 * (i % 3)), str(i), fill=(255, 0, 0))
    for i, (p, l, base) in enumerate(yt):
        draw.line([(0, p - y0), (x1 - x0, p - y0)], fill=(0, 120, 255) if l > 15 else (170, 210, 255))
        draw.text((base - x0 + 30 + 22 * (i % 3), p - y0 - 12), str(i), fill=(255, 0, 0))
    out = WORK / f"axes_p{page:03d}_{x0}_{y0}.png"
    img.save(out)
    print("wrote", out)
    return xt, yt, skew


# ----------------------------------------------------------------------------- calibration

class Axis:
    """Pixel <-> value map fitted by least squares to labelled ticks (linear or log10)."""

    def __init__(self, spec: dict):
        ticks = np.asarray(spec["ticks"], dtype=float)
        if ticks.ndim != 2 or ticks.shape[0] < 2:
            raise ValueError(f"axis {spec.get('name')}: at least two labelled ticks [pixel, value] are required")
        self.log = spec.get("scale", "linear") == "log"
        px, val = ticks[:, 0], ticks[:, 1]
        v = np.log10(val) if self.log else val
        self.slope, self.offset = np.polyfit(px, v, 1)
        resid = (px * self.slope + self.offset - v) / self.slope
        self.residual_px = float(np.sqrt(np.mean(resid ** 2)))

    def value(self, px):
        v = np.asarray(px) * self.slope + self.offset
        return 10 ** v if self.log else v

    def pixel(self, value):
        v = np.log10(value) if self.log else np.asarray(value, dtype=float)
        return (v - self.offset) / self.slope


class Calibration:
    """Page pixel <-> data map of one panel: two calibrated axes plus the scan's skew.

    x ticks are measured along the x-axis row y_axis_row, y ticks along the y-axis column
    y_axis_col. The scan is rotated by a fraction of a degree (about 8 px over a panel width on
    some pages, over 1 % of full scale), so a point is carried to the x axis parallel to the
    fitted y axis and to the y axis parallel to the fitted x axis before the axis maps apply.
    """

    def __init__(self, spec: dict, dark: np.ndarray | None = None):
        self.x, self.y = Axis(spec["x"]), Axis(spec["y"])
        skew = spec.get("skew")
        if skew is None and dark is not None:
            xt, yt, sk = detect_ticks(dark, tuple(spec["crop_px"]))
            row = float(np.mean([t[2] for t in xt])) if xt else float(spec["crop_px"][3])
            col = float(np.mean([t[2] for t in yt])) if yt else float(spec["crop_px"][0])
            skew = {"x_axis_dy_dx": sk[0], "y_axis_dx_dy": sk[1], "x_axis_row": row, "y_axis_col": col}
        self.skew = skew or {"x_axis_dy_dx": 0.0, "y_axis_dx_dy": 0.0,
                             "x_axis_row": float(spec["crop_px"][3]), "y_axis_col": float(spec["crop_px"][0])}
        self.sb, self.sl = self.skew["x_axis_dy_dx"], self.skew["y_axis_dx_dy"]
        self.yb, self.xl = self.skew["x_axis_row"], self.skew["y_axis_col"]

    def to_data(self, px, py):
        u = px - self.sl * (py - self.yb)
        v = py - self.sb * (px - self.xl)
        return self.x.value(u), self.y.value(v)

    def to_pixel(self, xv, yv):
        u, v = self.x.pixel(xv), self.y.pixel(yv)
        px = (u + self.sl * (v - self.sb * self.xl - self.yb)) / (1.0 - self.sl * self.sb)
        py = v + self.sb * (px - self.xl)
        return float(px), float(py)


# ----------------------------------------------------------------------------- snapping

def snap(dark, px, py, radius, half_box=14, x_slack=4, min_ink=12):
    """Centre of the ink nearest (px, py): argmax of a marker-sized box count within the radius.

    Returns (x, y, ink) or None when no ink is found.
    """
    h, w = dark.shape
    ys = np.arange(int(round(py - radius)), int(round(py + radius)) + 1)
    xs = np.arange(int(round(px - x_slack)), int(round(px + x_slack)) + 1)
    integral = np.pad(dark.astype(np.int32), ((1, 0), (1, 0))).cumsum(0).cumsum(1)

    def box(xc, yc):
        a, b = max(yc - half_box, 0), min(yc + half_box + 1, h)
        c, d = max(xc - half_box, 0), min(xc + half_box + 1, w)
        return integral[b, d] - integral[a, d] - integral[b, c] + integral[a, c]

    counts = np.array([[box(x, y) for x in xs] for y in ys])
    if counts.max() < min_ink:
        return None
    # the marker (or line) nearest to the rough reading: the local maximum of the ink profile
    # closest to it, among maxima holding at least half the ink of the strongest one
    profile = counts.max(axis=1)
    is_peak = np.r_[profile[0] >= profile[1], (profile[1:-1] >= profile[:-2]) & (profile[1:-1] >= profile[2:]),
                    profile[-1] >= profile[-2]]
    strong = is_peak & (profile >= max(min_ink, 0.5 * profile.max()))
    cand = np.flatnonzero(strong)
    iy = cand[np.argmin(np.abs(ys[cand] - py))]
    ix = int(np.argmax(counts[iy]))
    peak = counts[iy, ix]
    # sub-pixel: centre of the plateau of rows at the peak count in that column
    rows = ys[counts[:, ix] >= peak - 1]
    rows = rows[np.abs(rows - ys[iy]) <= half_box]
    return float(xs[ix]), float(rows.mean()), int(peak)


def cmd_run(manifest_path: Path, quiet=False):
    spec = json.loads(manifest_path.read_text())
    dark = page_dark(spec["page"])
    cal = Calibration(spec, dark)
    radius = spec.get("snap_radius_px", 15)
    half_box = spec.get("marker_half_px", 14)
    results = []
    for curve in spec["curves"]:
        mode = curve.get("mode", "snap")
        for pt in curve["points"]:
            xv, yv_rough = float(pt[0]), float(pt[1])
            point_mode = pt[2] if len(pt) > 2 else mode
            px, py = cal.to_pixel(xv, yv_rough)
            found = None if point_mode == "manual" else snap(dark, px, py, curve.get("snap_radius_px", radius), half_box)
            if found is None:
                rec = dict(x=xv, value=yv_rough, px=round(px, 1), py=round(py, 1), method="manual", shift_px=0.0)
            else:
                _, sy, ink = found
                rec = dict(x=xv, value=float(cal.to_data(px, sy)[1]), px=round(px, 1), py=round(sy, 1),
                           method="snapped", shift_px=round(sy - py, 1), ink=ink)
            rec["curve"] = curve["key"]
            results.append(rec)
    y_ticks = np.asarray(spec["y"]["ticks"], dtype=float)[:, 1]
    full_scale = float(np.log10(y_ticks.max() / y_ticks.min())) if cal.y.log else float(y_ticks.max() - y_ticks.min())
    spec["digitized"] = {
        "calibration": {"x_residual_px": round(cal.x.residual_px, 2), "y_residual_px": round(cal.y.residual_px, 2),
                        "x_units_per_px": float(cal.x.slope), "y_units_per_px": float(cal.y.slope),
                        "y_full_scale": full_scale, "y_full_scale_is_decades": cal.y.log,
                        "skew": cal.skew},
        "n_points": len(results),
        "n_manual": sum(r["method"] == "manual" for r in results),
        "points": results,
    }
    manifest_path.write_text(json.dumps(spec, indent=1) + "\n")
    write_overlay(spec, dark, cal, results)
    if not quiet:
        big = [r for r in results if r["method"] == "snapped" and abs(r["shift_px"]) > 0.7 * radius]
        print(f"{manifest_path.name}: {len(results)} points, {spec['digitized']['n_manual']} manual, "
              f"calibration residual x {cal.x.residual_px:.2f} px y {cal.y.residual_px:.2f} px, "
              f"skew {cal.sb:.4f}/{cal.sl:.4f}, {len(big)} snaps near the radius limit")
        for r in big:
            print(f"   check curve {r['curve']} x={r['x']}: shift {r['shift_px']} px")
    return spec


def write_overlay(spec, dark, cal, results, scale=0.5):
    x0, y0, x1, y1 = spec["crop_px"]
    base = Image.open(page_png(spec["page"])).convert("L").crop((x0, y0, x1, y1))
    img = Image.merge("RGB", [base.point(lambda v: 140 + v * 115 // 255)] * 3)
    draw = ImageDraw.Draw(img)
    # calibrated grid at the labelled ticks (light blue)
    _draw_grid(draw, spec, cal, (120, 170, 255))
    for r in results:
        cx, cy = r["px"] - x0, r["py"] - y0
        col = (230, 0, 0) if r["method"] == "snapped" else (255, 140, 0)
        draw.line([(cx - 9, cy), (cx + 9, cy)], fill=col, width=3)
        draw.line([(cx, cy - 9), (cx, cy + 9)], fill=col, width=3)
    labels = {}
    for r in results:
        labels[r["curve"]] = r  # last point of each curve
    for key, r in labels.items():
        draw.text((r["px"] - x0 + 10, r["py"] - y0 - 14), str(key), fill=(200, 0, 160))
    draw.text((6, 4), f"{spec['table']}  fig {spec['figure']}{spec.get('panel', '')}  p{spec['page']}", fill=(0, 0, 200))
    OVERLAYS.mkdir(exist_ok=True)
    img = img.resize((int(img.width * scale), int(img.height * scale)), Image.LANCZOS)
    img.convert("P", palette=Image.ADAPTIVE, colors=64).save(OVERLAYS / f"{spec['id']}.png", optimize=True)


def _draw_grid(draw, spec, cal, colour, values_x=None, values_y=None, label=False):
    """Calibrated (deskewed) lines at the labelled tick values, or at the given values."""
    x0, y0, x1, y1 = spec["crop_px"]
    vx = values_x if values_x is not None else [v for _, v in spec["x"]["ticks"]]
    vy = values_y if values_y is not None else [v for _, v in spec["y"]["ticks"]]
    ylo, yhi = sorted(float(v) for v in cal.to_data(np.array([x0, x0]), np.array([y1, y0]))[1])
    xlo, xhi = sorted(float(v) for v in cal.to_data(np.array([x0, x1]), np.array([y1, y1]))[0])
    for v in vx:
        a, b = cal.to_pixel(v, ylo), cal.to_pixel(v, yhi)
        draw.line([(a[0] - x0, a[1] - y0), (b[0] - x0, b[1] - y0)], fill=colour)
    for k, v in enumerate(vy):
        a, b = cal.to_pixel(xlo, v), cal.to_pixel(xhi, v)
        draw.line([(a[0] - x0, a[1] - y0), (b[0] - x0, b[1] - y0)], fill=colour)
        if label:
            draw.text((4, a[1] - y0 - 12), f"{v:.5g}", fill=(0, 0, 255))


def cmd_grid(manifest_path: Path, step_x=None, step_y=None):
    """Reading aid: the crop at full resolution with calibrated lines every step (written to work/)."""
    spec = json.loads(manifest_path.read_text())
    dark = page_dark(spec["page"])
    cal = Calibration(spec, dark)
    x0, y0, x1, y1 = spec["crop_px"]
    img = Image.open(page_png(spec["page"])).convert("RGB").crop((x0, y0, x1, y1))
    draw = ImageDraw.Draw(img)
    xt = np.sort(np.asarray(spec["x"]["ticks"], dtype=float)[:, 1])
    yt = np.sort(np.asarray(spec["y"]["ticks"], dtype=float)[:, 1])
    step_x = step_x or float(np.min(np.diff(xt))) / 2
    step_y = step_y or float(np.min(np.diff(yt))) / 5
    xs = np.arange(np.floor(xt.min() / step_x) * step_x - 4 * step_x, xt.max() + 4 * step_x, step_x)
    if cal.y.log:
        decades = np.arange(np.floor(np.log10(yt.min())) - 1, np.ceil(np.log10(yt.max())) + 1)
        ys = np.concatenate([k * 10 ** decades for k in range(1, 10)])
    else:
        ys = np.arange(np.floor(yt.min() / step_y) * step_y - 10 * step_y, yt.max() + 10 * step_y, step_y)
    _draw_grid(draw, spec, cal, (255, 160, 160), values_x=xs, values_y=ys, label=True)
    out = WORK / f"grid_{spec['id']}.png"
    img.save(out)
    print("wrote", out, f"(x step {step_x:g}, y step {step_y:g})")


def main(argv):
    if not argv:
        print(__doc__)
        return 2
    cmd, args = argv[0], argv[1:]
    if cmd == "render":
        print(page_png(int(args[0])))
    elif cmd == "axes":
        cmd_axes(int(args[0]), tuple(int(a) for a in args[1:5]))
    elif cmd == "grid":
        cmd_grid(Path(args[0]))
    elif cmd == "run":
        for a in args:
            cmd_run(Path(a))
    else:
        print(f"unknown command {cmd!r}; expected render, axes, grid or run")
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
