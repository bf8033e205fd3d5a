"""The synthetic PC-MRI scanner and the map metrics on fields with known answers (issue 4).

No LAMMPS: sample particles carry analytic velocity fields (`observation.analytic_frames`:
cubes aligned with the voxel grid, so a voxel's partial-volume average is a midpoint rule).
"""
from __future__ import annotations

import json

import numpy as np
import pytest

from dcmdt import measured, metrics
from dcmdt.observation import Protocol, analytic_frames, observe_frames

R, U = 0.02, 0.01                   # pipe radius (m), centre-line velocity (m/s)
X0 = 0.1                            # slice centre


def poiseuille(t, y, z):
    return U * (1 - (y * y + z * z) / R ** 2)


def in_pipe(y, z):
    return y * y + z * z < R * R


def image(protocol, field, inside, times, sub=4, dt=None):
    frames = analytic_frames(field, inside, protocol, X0, times, sub=sub)
    dt = dt if dt is not None else times[1] - times[0]
    return observe_frames(frames, protocol, {6: X0}, protocol.voxel_m / sub, dt)[6]


@pytest.mark.parametrize("averaging", ["phase", "linear"])
def test_poiseuille_mean_and_interior_shear(averaging):
    """Full pipe, noise off: the ROI mean is the exact mean U/2 within 1 %; central differences
    of the (quadratic) field are exact at interior voxels to the float32 round-off of the maps;
    the correct gradient is half the paper's 1/L convention."""
    pr = Protocol(noise=False, dynamics=1, averaging=averaging)
    im = image(pr, poiseuille, in_pipe, [0.0, 2.0])
    v, roi = im["velocity_cm_s"].astype(float), im["roi"]
    assert np.nanmean(v[0]) == pytest.approx(100 * U / 2, rel=0.01)
    g = metrics.shear_rate_map(v, roi, 100 * pr.voxel_m)[0]
    r_cm = np.hypot(pr.voxel_y_m()[None, :], pr.voxel_z_m()[:, None]) * 100
    interior = r_cm < 100 * R - 3 * 100 * pr.voxel_m      # all 4 neighbours well inside
    exact = 2 * 100 * U * r_cm / (100 * R) ** 2
    assert np.abs(g[interior] - exact[interior]).max() < 1e-6 * exact[interior].max()
    g_paper = metrics.shear_rate_map(v, roi, 100 * pr.voxel_m, "paper")[0]
    np.testing.assert_allclose(g_paper[roi[0]], 2 * g[roi[0]], rtol=1e-12)


def test_wall_shear_bias_at_scanner_voxels():
    """Bottom-wall shear of the pipe at 1.1 mm voxels against the exact wall shear 2U/R
    (1 /s here): the wall layer's central differences (0 beyond the ROI) read 0.718 /s, a bias
    of -28 % (docs/observation.md). Measured, stated, held to +-1 %."""
    pr = Protocol(noise=False, dynamics=1)
    im = image(pr, poiseuille, in_pipe, [0.0, 2.0])
    rows = metrics.map_metrics(im["velocity_cm_s"].astype(float), im["roi"], pr.voxel_m,
                               np.array([1.0]), 6, "x")
    exact = 2 * U / R
    assert rows[0]["bottom_wall_shear_rate_s"] / exact - 1 == pytest.approx(-0.282, abs=0.01)


def test_free_surface_half_pipe():
    """A half-filled pipe (free surface at z = 0, no shear there) is, by symmetry, the lower half
    of the full pipe's Poiseuille flow: exact mean U/2, exact area pi R^2 / 2."""
    pr = Protocol(noise=False, dynamics=1)
    im = image(pr, poiseuille, lambda y, z: in_pipe(y, z) & (z < 0), [0.0, 2.0])
    v, roi = im["velocity_cm_s"].astype(float), im["roi"]
    assert np.nanmean(v[0]) == pytest.approx(100 * U / 2, rel=0.01)
    area_cm2 = roi[0].sum() * (100 * pr.voxel_m) ** 2
    assert area_cm2 == pytest.approx(np.pi * (100 * R) ** 2 / 2, rel=0.05)
    assert not roi[0][: int(pr.centre_index)].any()      # nothing above the surface row


def test_noise_at_rest():
    """Fluid at rest: per-voxel standard deviation 6.4e-3 cm/s within 5 % and a mean within
    3 standard errors of the protocol's 4.32e-4 cm/s."""
    pr = Protocol(dynamics=30, seed=7)
    im = image(pr, lambda t, y, z: 0.0 * y, in_pipe, np.arange(0.0, 60.01, 2.0), sub=1, dt=2.0)
    vals = im["velocity_cm_s"][im["roi"]].astype(float)
    assert vals.std() == pytest.approx(6.4e-3, rel=0.05)
    assert abs(vals.mean() - 4.32e-4) < 3 * 6.4e-3 / np.sqrt(vals.size)
    again = image(pr, lambda t, y, z: 0.0 * y, in_pipe, np.arange(0.0, 60.01, 2.0), sub=1, dt=2.0)
    np.testing.assert_array_equal(im["velocity_cm_s"], again["velocity_cm_s"])   # seeded


def test_venc_wrap():
    """3.5 cm/s through a VENC of 3 cm/s reads -2.5 cm/s."""
    pr = Protocol(noise=False, dynamics=1)
    im = image(pr, lambda t, y, z: 0.035 + 0.0 * y, in_pipe, [0.0, 2.0], sub=1)
    np.testing.assert_allclose(im["velocity_cm_s"][im["roi"]], -2.5, atol=1e-5)


def test_background_offset_adds():
    pr = Protocol(noise=False, dynamics=1, background_offset_cm_s=0.2)
    im = image(pr, lambda t, y, z: 0.005 + 0.0 * y, in_pipe, [0.0, 2.0], sub=1)
    np.testing.assert_allclose(im["velocity_cm_s"][im["roi"]], 0.7, atol=1e-5)


@pytest.mark.parametrize("averaging", ["phase", "linear"])
def test_temporal_binning_exact_window_means(averaging):
    """A uniform field v(t) = a + b t, frames every 0.25 s: each 2 s dynamic holds the exact
    window mean a + b t_mid (the trapezoidal rule is exact for linear signals; the phase average
    of a symmetric spread of phases is its centre). A quadratic c t^2 shows the rule's known
    error, c dt^2 / 6 per window mean."""
    pr = Protocol(noise=False, dynamics=5, averaging=averaging)
    times = np.arange(0.0, 10.001, 0.25)
    a, b = 0.002, 0.001
    im = image(pr, lambda t, y, z: a + b * t + 0.0 * y, in_pipe, times, sub=1)
    means = [im["velocity_cm_s"][k][im["roi"][k]].mean() for k in range(5)]
    exact = [100 * (a + b * tm) for tm in pr.dynamic_times_s(5)]
    np.testing.assert_allclose(means, exact, atol=2e-6)
    c = 2e-4
    im = image(pr, lambda t, y, z: c * t * t + 0.0 * y, in_pipe, times, sub=1)
    got = [im["velocity_cm_s"][k][im["roi"][k]].mean() for k in range(5)]
    want = [100 * c * ((t1 ** 3 - t0 ** 3) / 3 / 2.0 + 0.25 ** 2 / 6)
            for t0, t1 in (pr.window(k) for k in range(5))]
    np.testing.assert_allclose(got, want, rtol=2e-3 if averaging == "phase" else 1e-5)


def test_incomplete_windows_are_refused():
    pr = Protocol(noise=False, dynamics=2)
    frames = analytic_frames(poiseuille, in_pipe, pr, X0, np.arange(0.0, 3.01, 0.25), sub=1)
    with pytest.raises(ValueError, match="did not receive a full window"):
        observe_frames(frames, pr, {6: X0}, pr.voxel_m, 0.25)


def test_invalid_protocol_names_the_field():
    with pytest.raises(ValueError, match="venc_cm_s has value -1"):
        Protocol(venc_cm_s=-1)
    with pytest.raises(ValueError, match="averaging has value 'mean'"):
        Protocol(averaging="mean")


# --- the measured data set on disk ----------------------------------------------------------

def _write_set(tmp_path, dynamics=3):
    pr = Protocol(dynamics=dynamics, seed=3)
    times = np.arange(0.0, 2.0 * dynamics + 0.01, 2.0)
    im = image(pr, poiseuille, lambda y, z: in_pipe(y, z) & (z < 0.005), times, sub=1, dt=2.0)
    from dcmdt.observation import manifest_protocol
    c = pr.centre_index * pr.voxel_m
    out = tmp_path / "ds"
    measured.write(out, manifest_protocol(pr, dynamics),
                   {"speed": "slow", "speed_cm_s": 0.4, "fluid": "LOVIS", "fill": 0.6},
                   {6: im, 2: im}, {2: 0.03, 6: X0}, {"source": "test"},
                   {2: [0.03, -c, c], 6: [X0, -c, c]})
    return out, im


def test_data_set_round_trip(tmp_path):
    out, im = _write_set(tmp_path)
    ds = measured.load(out)
    assert sorted(ds.slices) == [2, 6]
    assert ds.dynamic_times_s.tolist() == [1.0, 3.0, 5.0]
    np.testing.assert_array_equal(ds.slices[6].roi, im["roi"])
    v = ds.slices[6].velocity_cm_s
    np.testing.assert_array_equal(np.isnan(v), ~im["roi"])
    np.testing.assert_allclose(v[im["roi"]], im["velocity_cm_s"][im["roi"]])


def test_a_dry_slice_is_a_measurement(tmp_path):
    """A slice the fluid has left (a tilted lumen drains the highest segment) has an empty ROI
    in some dynamics: it loads, and its metrics say what a scanner saw: no flow (0 ml/s, 0
    samples), no velocity or shear to read (NaN), which the TSS leaves out; the wet
    dynamics' metrics are those of the same maps unchanged."""
    from dcmdt.stats import tss
    out, im = _write_set(tmp_path)
    roi = im["roi"].copy()
    roi[1] = False                                      # dynamic 1 dry
    v = np.where(roi, im["velocity_cm_s"], np.nan).astype(np.float32)
    _rewrite_slice(out, "slice_seg06.npz", velocity_cm_s=v, roi=roi)
    ds = measured.load(out)
    sl = ds.slices[6]
    rows = metrics.map_metrics(sl.velocity_cm_s, sl.roi, ds.voxel_m, ds.dynamic_times_s, 6, "m")
    wet = metrics.map_metrics(im["velocity_cm_s"].astype(float), im["roi"], ds.voxel_m,
                              ds.dynamic_times_s, 6, "m")
    assert rows[1]["samples"] == 0 and rows[1]["flow_rate_ml_s"] == 0.0
    for k in ("mean_velocity_cm_s", "peak_velocity_cm_s", "bottom_wall_shear_rate_s"):
        assert np.isnan(rows[1][k])
    for d in (0, 2):
        assert rows[d] == wet[d]
    model = np.array([r["mean_velocity_cm_s"] for r in wet])
    meas = np.array([r["mean_velocity_cm_s"] for r in rows])
    assert tss(model, meas) == pytest.approx(0.0, abs=1e-12)   # the dry dynamic left out


def _rewrite_manifest(out, change):
    m = json.loads((out / "manifest.json").read_text())
    change(m)
    (out / "manifest.json").write_text(json.dumps(m))


def _rewrite_slice(out, name, **arrays):
    path = out / name
    with np.load(path) as z:
        data = {k: z[k] for k in z.files}
    data.update(arrays)
    np.savez_compressed(path, **data)
    _rewrite_manifest(out, lambda m: m["files_sha256"].update({name: measured.sha256(path)}))


@pytest.mark.parametrize("case, match", [
    ("no_manifest", "manifest.json: missing"),
    ("venc_absent", "field 'venc_cm_s' is missing"),
    ("missing_slice", "slice_seg02.npz: missing"),
    ("wrong_shape", "field 'velocity_cm_s' has shape"),
    ("nan_in_roi", "NaN or infinite values inside the ROI"),
    ("times_mismatch", "has shape"),
    ("bad_fluid", "field 'fluid' has value 'water'"),
    ("checksum", "checksum differs"),
    ("over_venc", "exceeds the VENC"),
])
def test_loader_rejects_malformed(tmp_path, case, match):
    out, im = _write_set(tmp_path)
    v = np.load(out / "slice_seg06.npz")["velocity_cm_s"]
    if case == "no_manifest":
        (out / "manifest.json").unlink()
    elif case == "venc_absent":
        _rewrite_manifest(out, lambda m: m["protocol"].pop("venc_cm_s"))
    elif case == "missing_slice":
        (out / "slice_seg02.npz").unlink()
    elif case == "wrong_shape":
        _rewrite_slice(out, "slice_seg06.npz", velocity_cm_s=v[:, :-1, :])
    elif case == "nan_in_roi":
        bad = v.copy()
        i, j = np.argwhere(im["roi"][1])[0]
        bad[1, i, j] = np.nan
        _rewrite_slice(out, "slice_seg06.npz", velocity_cm_s=bad)
    elif case == "times_mismatch":
        _rewrite_manifest(out, lambda m: m["protocol"]["dynamic_times_s"].append(7.0))
    elif case == "bad_fluid":
        _rewrite_manifest(out, lambda m: m["condition"].update(fluid="water"))
    elif case == "checksum":
        with np.load(out / "slice_seg06.npz") as z:
            data = {k: z[k] for k in z.files}
        data["velocity_cm_s"] = np.where(im["roi"], v * 0.5, np.nan).astype(np.float32)
        np.savez_compressed(out / "slice_seg06.npz", **data)
    elif case == "over_venc":
        _rewrite_slice(out, "slice_seg06.npz",
                       velocity_cm_s=np.where(im["roi"], 5.0, np.nan).astype(np.float32))
    with pytest.raises(measured.MeasuredDataError, match=match):
        measured.load(out)
