#!/usr/bin/python3
"""Peer timing: render a volume with VTK's vtkFixedPointVolumeRayCastMapper (benchmark only).

Renders the view that docs/design.md §3 defines for ZeroCast (orthographic or perspective camera from
azimuth, elevation and zoom, step in units of min(spacing), the same transfer function, shaded
with the TF's Blinn-Phong coefficients when asked) so that `zerocast render` and VTK can be
timed on the same volume, image size, step, TF, shading and thread count (see
bench/vtk_compare.md). Several azimuths (--azimuths) give the median over the views. Usage: xvfb-run -a python3 bench/vtk_compare.py --help.
Needs Debian's python3-vtk9 and xvfb; a python3 that cannot import vtk (e.g. pyenv's) re-runs
the script with /usr/bin/python3. Exit: 0 ok, 1 bad input or failure, 2 bad usage.
"""
import argparse
import json
import math
import os
import statistics
import sys
import time

PROG = "vtk_compare"
RAW_TYPES = {"u8": ("SetDataScalarTypeToUnsignedChar", 1),
             "u16": ("SetDataScalarTypeToUnsignedShort", 2),
             "i16": ("SetDataScalarTypeToShort", 2)}
TF_KEYS = {"points", "shade", "ambient", "diffuse", "specular", "shininess", "name", "comment"}


class InputError(Exception):
    """Bad input: printed as 'vtk_compare: error: ...', exit status 1."""


def import_vtk():
    try:
        import vtk
        return vtk
    except ImportError:
        if os.path.exists("/usr/bin/python3") and not os.environ.get("VTK_COMPARE_REEXEC"):
            os.environ["VTK_COMPARE_REEXEC"] = "1"
            os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
        raise InputError("cannot import vtk: apt-get install -y python3-vtk9 xvfb")


def numbers(count, cast, sep=","):
    def parse(text):
        try:
            vals = [cast(p) for p in text.split(sep)]
        except ValueError:
            vals = []
        if len(vals) != count or not all(math.isfinite(v) and v > 0 for v in vals):
            raise argparse.ArgumentTypeError(f"expected {count} positive numbers: {text!r}")
        return vals
    return parse


def parse_args(argv):
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split("\n")[0])
    p.add_argument("volume", help=".nii, .nii.gz or headerless little-endian .raw")
    p.add_argument("--raw-dims", type=numbers(3, int), metavar="X,Y,Z")
    p.add_argument("--raw-type", choices=sorted(RAW_TYPES))
    p.add_argument("--raw-spacing", type=numbers(3, float), default=[1.0] * 3, metavar="SX,SY,SZ")
    p.add_argument("--tf", required=True, help='ZeroCast TF JSON {"points": [[v,r,g,b,a],...]}')
    p.add_argument("--size", type=numbers(2, int, "x"), default=[512, 512], metavar="WxH")
    p.add_argument("--step", type=float, default=0.5, help="in units of min(spacing)")
    p.add_argument("--azimuth", type=float, default=0.0,
                   help="degrees about the patient's superior axis; 0 is the anterior view")
    p.add_argument("--elevation", type=float, default=0.0, help="degrees in [-90, 90]")
    p.add_argument("--zoom", type=float, default=1.0)
    p.add_argument("--perspective", type=float, default=0.0, metavar="FOV",
                   help="field of view in degrees (0: orthographic)")
    p.add_argument("--azimuths", help="comma-separated degrees: time each view, report the "
                   "median over them (overrides --azimuth)")
    p.add_argument("--shade", action="store_true",
                   help="Blinn-Phong shading with the TF's coefficients (also when the TF says so)")
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--output", help="write the VTK image (.png)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    a = p.parse_args(argv)
    a.is_raw = a.volume.lower().endswith(".raw")
    if a.is_raw and (a.raw_dims is None or a.raw_type is None):
        p.error("a .raw volume needs --raw-dims X,Y,Z and --raw-type u8|u16|i16")
    if not a.is_raw and not a.volume.lower().endswith((".nii", ".nii.gz")):
        p.error(f"VOLUME must end in .nii, .nii.gz or .raw: {a.volume}")
    if a.threads < 1 or a.repeats < 1:
        p.error("--threads and --repeats must be at least 1")
    if a.output and not a.output.lower().endswith(".png"):
        p.error("--output must end in .png")
    try:
        a.views = ([float(x) for x in a.azimuths.split(",")] if a.azimuths else [a.azimuth])
    except ValueError:
        p.error(f"--azimuths must be comma-separated numbers: {a.azimuths!r}")
    return a


def check_input(a):
    """The refusals of `zerocast render` (exit 1), and what would fail only after rendering."""
    checks = [(math.isfinite(a.step) and a.step > 0, f"--step {a.step} must be positive"),
              (math.isfinite(a.azimuth), f"--azimuth {a.azimuth} must be finite"),
              (-90 <= a.elevation <= 90, f"--elevation {a.elevation} must be within [-90, 90]"),
              (math.isfinite(a.zoom) and a.zoom > 0, f"--zoom {a.zoom} must be positive"),
              (0 <= a.perspective < 180, f"--perspective {a.perspective} must lie in [0, 180)"),
              (all(math.isfinite(v) for v in a.views), "--azimuths must be finite"),
              (os.path.isfile(a.volume), f"cannot read {a.volume}: no such file"),
              (not a.output or os.path.isdir(os.path.dirname(os.path.abspath(a.output))),
               f"--output {a.output}: no such directory"),
              (os.environ.get("DISPLAY"), "no X display: run under xvfb-run -a")]
    for ok, msg in checks:
        if not ok:
            raise InputError(msg)


SHADING_DEFAULTS = {"ambient": 0.3, "diffuse": 0.7, "specular": 0.2, "shininess": 20.0}


def load_tf(path):
    """ZeroCast's TF file, with its checks → (points sorted stably by value, shade flag,
    shading coefficients)."""
    try:
        with open(path, encoding="utf-8") as f:
            doc = json.load(f)
    except OSError as e:
        raise InputError(f"cannot read --tf {path}: {e.strerror}")
    except ValueError as e:
        raise InputError(f"{path}: invalid JSON: {e}")
    if not isinstance(doc, dict) or not isinstance(doc.get("points"), list) or not doc["points"]:
        raise InputError(f'{path}: expected an object with a non-empty "points" list')
    unknown = sorted(set(doc) - TF_KEYS)
    if unknown:
        raise InputError(f"{path}: unknown key {unknown[0]!r}")
    pts = []
    for i, pt in enumerate(doc["points"]):
        if not (isinstance(pt, list) and len(pt) == 5 and all(
                type(x) in (int, float) and math.isfinite(x) for x in pt)):
            raise InputError(f"{path}: points[{i}] must be [value, r, g, b, alpha] numbers")
        if not all(0 <= x <= 1 for x in pt[1:]):
            raise InputError(f"{path}: points[{i}]: r, g, b and alpha must lie in [0, 1]")
        pts.append([float(x) for x in pt])
    pts.sort(key=lambda q: q[0])  # stable: equal values keep file order and make a step
    coeffs = {}
    for key, default in SHADING_DEFAULTS.items():
        v = doc.get(key, default)
        if type(v) not in (int, float) or not math.isfinite(v) or v < 0:
            raise InputError(f"{path}: {key} must be a finite number >= 0")
        coeffs[key] = float(v)
    return pts, doc.get("shade") is True, coeffs


def read_volume(vtk, a):
    """→ (vtkImageData in the file's storage order, (scl_slope, scl_inter))."""
    if a.is_raw:
        (nx, ny, nz), (set_type, nbytes) = a.raw_dims, RAW_TYPES[a.raw_type]
        want, have = nx * ny * nz * nbytes, os.path.getsize(a.volume)
        if have != want:
            raise InputError(f"{a.volume}: {have} bytes, {nx}x{ny}x{nz} {a.raw_type} needs {want}")
        r = vtk.vtkImageReader2()
        getattr(r, set_type)()
        r.SetFileName(a.volume)
        r.SetFileDimensionality(3)
        r.FileLowerLeftOn()  # storage order; the default flips rows
        r.SetDataByteOrderToLittleEndian()
        r.SetDataExtent(0, nx - 1, 0, ny - 1, 0, nz - 1)
        r.SetDataSpacing(*a.raw_spacing)
        r.Update()
        img, rescale = r.GetOutput(), (1.0, 0.0)
    else:
        r = vtk.vtkNIFTIImageReader()
        if not r.CanReadFile(a.volume):
            raise InputError(f"{a.volume}: not a NIfTI file that vtkNIFTIImageReader reads")
        r.SetFileName(a.volume)
        r.Update()
        h = r.GetNIFTIHeader()
        if h.GetSFormCode() > 0:
            rows = [h.GetSRowX(), h.GetSRowY(), h.GetSRowZ()]
            diagonal = all((rows[i][j] > 0) == (i == j) and (i == j or rows[i][j] == 0)
                           for i in range(3) for j in range(3))
        elif h.GetQFormCode() > 0:
            diagonal = (h.GetQuaternB(), h.GetQuaternC(), h.GetQuaternD()) == (0, 0, 0) and \
                r.GetQFac() > 0
        else:
            diagonal = True  # pixdim alone: index axes are R, A, S
        if not diagonal:
            raise InputError(f"{a.volume}: not stored RAS with a diagonal affine; this peer "
                             "renders docs/design.md §3's world frame only for such volumes")
        img, slope = r.GetOutput(), r.GetRescaleSlope()
        rescale = (slope, r.GetRescaleIntercept()) if slope != 0 else (1.0, 0.0)
        if r.GetQFac() < 0:  # VTK reversed the slices; ZeroCast keeps the file's order
            flip = vtk.vtkImageFlip()
            flip.SetFilteredAxis(2)
            flip.SetInputData(img)
            flip.Update()
            img = flip.GetOutput()
    if img.GetNumberOfPoints() == 0 or img.GetPointData().GetScalars() is None:
        raise InputError(f"{a.volume}: no voxels read")
    if img.GetNumberOfScalarComponents() != 1 or min(img.GetDimensions()) < 2:
        raise InputError(f"{a.volume}: {img.GetNumberOfScalarComponents()} components, dims "
                         f"{img.GetDimensions()}: needs 1 component and >= 2 voxels per axis")
    # docs/design.md §3 centres voxel i at (i + 1/2)·s; VTK puts point i at origin + i·s.
    img.SetOrigin(*[s / 2 for s in img.GetSpacing()])
    return img, rescale


def volume_property(vtk, points, rescale, unit_distance, shading):
    """The same points in stored units. An equal-value group is a step: its first point is
    placed just below the value, its last at it (ZeroCast is right-continuous). `shading`:
    None, or docs/design.md §3's Blinn-Phong coefficients (VTK lights the volume with the renderer's
    headlight, as docs/design.md §3's light along −ω)."""
    slope, inter = rescale
    color, opacity = vtk.vtkColorTransferFunction(), vtk.vtkPiecewiseFunction()
    groups = {}
    for pt in points:
        groups.setdefault(pt[0], []).append(pt)
    for v, group in groups.items():
        placed = [(v, group[-1])]
        if len(group) > 1:
            placed.insert(0, (v - 1e-6 * max(1.0, abs(v)), group[0]))
        for value, (_, r, g, b, alpha) in placed:
            color.AddRGBPoint((value - inter) / slope, r, g, b)
            opacity.AddPoint((value - inter) / slope, alpha)
    prop = vtk.vtkVolumeProperty()
    prop.SetColor(color)
    prop.SetScalarOpacity(opacity)
    prop.SetScalarOpacityUnitDistance(unit_distance)  # alpha is per slab of min(spacing)
    prop.SetInterpolationTypeToLinear()
    if shading:
        prop.ShadeOn()
        prop.SetAmbient(shading["ambient"])
        prop.SetDiffuse(shading["diffuse"])
        prop.SetSpecular(shading["specular"])
        prop.SetSpecularPower(shading["shininess"])
    else:
        prop.ShadeOff()
    return prop


def setup_camera(cam, img, a, azimuth, width, height):
    """docs/design.md §3 camera in patient space (RAS; the volume's index axes are R, A, S here): d, r,
    u in double; orthographic with half-extent R/zoom over min(W, H), or perspective with the
    eye at c − (R/sin(FOV/2))/zoom·d and FOV over min(W, H). Azimuth 0 is the anterior view."""
    box = [n * s for n, s in zip(img.GetDimensions(), img.GetSpacing())]
    c, radius = [b / 2 for b in box], math.sqrt(sum(b * b for b in box)) / 2
    th, ph = math.radians(azimuth), math.radians(a.elevation)
    d = [math.sin(th) * math.cos(ph), -math.cos(th) * math.cos(ph), -math.sin(ph)]
    if abs(math.cos(ph)) < 1e-9:
        r = [-math.cos(th), -math.sin(th), 0.0]
    else:  # normalize(d × ẑ)
        r = [d[1] / math.hypot(d[0], d[1]), -d[0] / math.hypot(d[0], d[1]), 0.0]
    u = [r[1] * d[2] - r[2] * d[1], r[2] * d[0] - r[0] * d[2], r[0] * d[1] - r[1] * d[0]]
    cam.SetFocalPoint(*c)
    cam.SetViewUp(*u)  # VTK's screen right is d × up = r, as in docs/design.md §3
    if a.perspective > 0:
        half = math.radians(a.perspective) / 2
        cam.ParallelProjectionOff()
        cam.SetPosition(*[ci - radius / math.sin(half) / a.zoom * di for ci, di in zip(c, d)])
        # VTK's view angle spans the viewport's height; docs/design.md §3's FOV spans min(W, H).
        cam.SetViewAngle(math.degrees(2 * math.atan(math.tan(half) * height / min(width, height))))
    else:
        cam.ParallelProjectionOn()
        cam.SetPosition(*[ci - 2 * radius * di for ci, di in zip(c, d)])
        # VTK's parallel scale is half the viewport *height*; docs/design.md §3's R/zoom spans min(W, H).
        cam.SetParallelScale(radius / a.zoom * height / min(width, height))


def build_scene(vtk, img, prop, a, width, height):
    """The mapper, its renderer and an offscreen window (the camera is set per view)."""
    vtk.vtkMultiThreader.SetGlobalMaximumNumberOfThreads(a.threads)
    mapper, volume, ren = (vtk.vtkFixedPointVolumeRayCastMapper(), vtk.vtkVolume(),
                           vtk.vtkRenderer())
    mapper.SetInputData(img)
    mapper.SetBlendModeToComposite()
    mapper.AutoAdjustSampleDistancesOff()
    mapper.LockSampleDistanceToInputSpacingOff()
    mapper.SetSampleDistance(a.step * min(img.GetSpacing()))
    mapper.SetImageSampleDistance(1.0)  # one ray per pixel
    mapper.SetNumberOfThreads(a.threads)
    volume.SetMapper(mapper)
    volume.SetProperty(prop)
    ren.SetBackground(0, 0, 0)
    ren.AddVolume(volume)
    win = vtk.vtkRenderWindow()
    win.SetOffScreenRendering(1)
    win.SetSize(width, height)
    win.AddRenderer(ren)
    return mapper, ren, win


def write_png(vtk, win, path):
    grab, png = vtk.vtkWindowToImageFilter(), vtk.vtkPNGWriter()
    grab.SetInput(win)
    grab.ReadFrontBufferOff()
    png.SetFileName(path)
    png.SetInputConnection(grab.GetOutputPort())
    png.Write()
    if png.GetErrorCode():
        raise InputError(f"cannot write {path}")


def main(argv):
    a = parse_args(argv)
    width, height = a.size
    try:
        check_input(a)
        vtk = import_vtk()
        points, tf_shade, coeffs = load_tf(a.tf)
        shade = a.shade or tf_shade
        os.environ.setdefault("LP_NUM_THREADS", str(a.threads))  # Mesa llvmpipe's GL threads
        img, rescale = read_volume(vtk, a)
        prop = volume_property(vtk, points, rescale, min(img.GetSpacing()),
                               coeffs if shade else None)
        mapper, ren, win = build_scene(vtk, img, prop, a, width, height)
        view_times, view_cast = [], []
        for azimuth in a.views:
            setup_camera(ren.GetActiveCamera(), img, a, azimuth, width, height)
            ren.ResetCameraClippingRange()
            win.Render()  # warm-up, excluded: GL context, tables, space-leaping min-max volume
            if tuple(win.GetSize()) != (width, height):
                raise InputError(f"render window is {win.GetSize()}, not {width}x{height}")
            times, cast = [], []  # the fixed-point mapper re-casts every ray on each Render
            for _ in range(a.repeats):
                t0 = time.perf_counter()
                win.Render()
                times.append(time.perf_counter() - t0)
                cast.append(mapper.GetTimeToDraw())  # the mapper's own timer: ray cast + blit
            view_times.append(times)
            view_cast.append(cast)
        if a.output:
            write_png(vtk, win, a.output)
    except InputError as e:
        print(f"{PROG}: error: {e}", file=sys.stderr)
        return 1
    # One view: the median of its renders; several: the median of the views' medians.
    medians = [statistics.median(t) for t in view_times]
    med, version = statistics.median(medians), vtk.vtkVersion.GetVTKVersion()
    mapper_med = statistics.median([statistics.median(c) for c in view_cast])
    if a.json:
        print(json.dumps({"vtk_seconds_median": med, "vtk_seconds": view_times[-1],
                          "vtk_version": version, "width": width, "height": height,
                          "step": a.step, "threads": a.threads, "shade": shade,
                          "perspective": a.perspective, "zoom": a.zoom,
                          "views": [{"azimuth": az, "vtk_seconds_median": m}
                                    for az, m in zip(a.views, medians)],
                          "vtk_mapper_threads": mapper.GetNumberOfThreads(),
                          "vtk_mapper_seconds_median": mapper_med}))
    else:
        print(f"VTK {version} vtkFixedPointVolumeRayCastMapper {width}x{height} step {a.step} "
              f"threads {a.threads}{' shaded' if shade else ''}: median {med:.4f} s over "
              f"{len(a.views)} view(s) of {a.repeats} renders "
              f"({', '.join(f'{m:.4f}' for m in medians)})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
