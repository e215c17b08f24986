"""The Mitsuba plugins of examples/mitsuba/ (docs/mitsuba.md): the Gaussian lobe's battery.

Through the loaded Mitsuba objects (mi.load_dict of the registered plugins):
the phase function and its sampler's pdf each integrate to 1 over the sphere
(a quadrature of the test's own, not the plugin's), eval is the documented
exp(-theta^2/(4B)) / N(B) with theta measured between -wi and wo (the
propagation directions), sample's weight is eval/pdf, and the sampler's
directions follow its pdf (chi-square over (theta, phi) cells with sparse
cells pooled, Sidak-corrected over the widths). The beam light's intensity
integrates to its power. Skipped when mitsuba is not importable."""
import math
import pathlib
import sys

import numpy as np
import pytest

mi = pytest.importorskip("mitsuba", reason="mitsuba not installed (pip install '.[mitsuba]')")

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parents[1] / "examples" / "mitsuba"))

WIDTHS = [1e-4, 0.05, 0.3, 2.0, 100.0]  # rad^2: a narrow lobe, the paper's, wide, near-isotropic
ALPHA = 0.01  # the family-wise level of the chi-square tests


@pytest.fixture(scope="module")
def plugins():
    mi.set_variant("scalar_rgb")
    import plugins as p

    p.register()
    return p


def _interaction(wi):
    mei = mi.MediumInteraction3f()
    mei.wi = mi.Vector3f(*wi)
    return mei


WI = tuple(np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81]))  # towards where the path came from


def _frame(axis):
    """An orthonormal (s, t, axis) of the test's own (Gram-Schmidt on a fixed helper)."""
    axis = np.asarray(axis, float)
    helper = np.array([1.0, 0.0, 0.0]) if abs(axis[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    s = helper - axis * helper.dot(axis)
    s /= np.linalg.norm(s)
    return s, np.cross(axis, s), axis


def _direction(theta, phi, axis):
    s, t, a = _frame(axis)
    return math.sin(theta) * (math.cos(phi) * s + math.sin(phi) * t) + math.cos(theta) * a


def _theta_grid(B, n=4000):
    """Midpoint nodes in theta on [0, pi], dense where the lobe lives."""
    top = min(math.pi, 16.0 * math.sqrt(B))
    inner = (np.arange(n) + 0.5) * top / n
    if top >= math.pi:
        return inner, np.full(n, top / n)
    outer = top + (np.arange(n) + 0.5) * (math.pi - top) / n
    return np.concatenate([inner, outer]), np.concatenate([np.full(n, top / n), np.full(n, (math.pi - top) / n)])


def _values(phase, B):
    """eval and pdf over the theta grid (phi = 0.7: the lobe is rotationally symmetric), and
    the angles of the float32 directions Mitsuba was given."""
    ctx, mei = mi.PhaseFunctionContext(), _interaction(WI)
    prop = -np.array(mei.wi, dtype=float)
    th, w = _theta_grid(B)
    ev, pdf, th32 = np.empty_like(th), np.empty_like(th), np.empty_like(th)
    for k, t in enumerate(th):
        wo = mi.Vector3f(*_direction(t, 0.7, prop))
        v, p = phase.eval_pdf(ctx, mei, wo)
        d = np.array(wo, dtype=float)
        d /= np.linalg.norm(d)
        ev[k], pdf[k], th32[k] = v[0], p, 2.0 * math.atan2(np.linalg.norm(d - prop), np.linalg.norm(d + prop))
    return th, w, ev, pdf, th32


@pytest.mark.parametrize("B", WIDTHS)
def test_phase_normalised_and_documented(plugins, B):
    phase = mi.load_dict({"type": "beamshaft_gaussian", "B": B})
    th, w, ev, pdf, th32 = _values(phase, B)
    jac = 2.0 * math.pi * np.sin(th) * w
    assert abs(np.sum(ev * jac) - 1.0) < 2e-4, "the phase function is not normalised over the sphere"
    assert abs(np.sum(pdf * jac) - 1.0) < 2e-4, "the sampler's pdf is not normalised over the sphere"
    # the documented shape: eval / exp(-theta^2/(4B)) is one constant, 1 / N(B) (float32 output)
    shape = np.exp(-th32 ** 2 / (4.0 * B))
    keep = shape > 1e-30
    ratio = ev[keep] / shape[keep]
    assert np.allclose(ratio, ratio[0], rtol=2e-6), "eval is not exp(-theta^2/(4B)) up to a constant"


@pytest.mark.parametrize("B", WIDTHS)
def test_sample_weight_is_eval_over_pdf(plugins, B):
    phase = mi.load_dict({"type": "beamshaft_gaussian", "B": B})
    ctx, mei = mi.PhaseFunctionContext(), _interaction(WI)
    rng = np.random.default_rng(11)
    for u in rng.random((200, 2)):
        wo, weight, pdf = phase.sample(ctx, mei, 0.5, mi.Point2f(*u))
        v, p = phase.eval_pdf(ctx, mei, wo)
        assert abs(np.linalg.norm(np.array(wo)) - 1.0) < 1e-5
        assert p == pytest.approx(pdf, rel=1e-3, abs=1e-30)
        assert weight[0] == pytest.approx(v[0] / p, rel=1e-3)


def _chi2_upper_p(x2: float, dof: int) -> float:
    """P(chi^2_dof > x2), Wilson-Hilferty (accurate to ~1e-3 in p for dof >= 10)."""
    z = ((x2 / dof) ** (1.0 / 3.0) - (1.0 - 2.0 / (9.0 * dof))) / math.sqrt(2.0 / (9.0 * dof))
    return 0.5 * math.erfc(z / math.sqrt(2.0))


@pytest.mark.parametrize("B", WIDTHS)
def test_sampler_matches_pdf(plugins, B):
    """Chi-square of sampled (theta, phi) against the pdf integrated over each cell."""
    phase = mi.load_dict({"type": "beamshaft_gaussian", "B": B})
    n_samples, n_theta, n_phi = 40000, 24, 4
    th, w, _, pdf, _ = _values(phase, B)
    # theta cell edges at equal-probability points of the pdf (the test's own quadrature)
    mass = np.cumsum(pdf * 2.0 * math.pi * np.sin(th) * w)
    edges_t = np.interp(np.linspace(0, mass[-1], n_theta + 1), np.concatenate([[0], mass]),
                        np.concatenate([[0], th + w / 2]))
    edges_t[0], edges_t[-1] = 0.0, math.pi
    cell_mass = np.diff(np.interp(edges_t, np.concatenate([[0], th + w / 2]), np.concatenate([[0], mass])))
    expected = np.repeat(cell_mass[:, None] / n_phi, n_phi, axis=1) * n_samples / mass[-1]

    ctx, mei = mi.PhaseFunctionContext(), _interaction(WI)
    s, t, a = _frame(-np.asarray(WI))
    rng = np.random.default_rng(5)
    counts = np.zeros((n_theta, n_phi))
    for u in rng.random((n_samples, 2)):
        wo, _, _ = phase.sample(ctx, mei, 0.5, mi.Point2f(*u))
        d = np.array(wo)
        theta = 2.0 * math.atan2(np.linalg.norm(d - a), np.linalg.norm(d + a))
        phi = math.atan2(d.dot(t), d.dot(s)) % (2.0 * math.pi)
        i = min(np.searchsorted(edges_t, theta, side="right") - 1, n_theta - 1)
        counts[i, min(int(phi / (2.0 * math.pi) * n_phi), n_phi - 1)] += 1
    e, c = expected.ravel(), counts.ravel()
    sparse = e < 5
    x2 = float(np.sum((c[~sparse] - e[~sparse]) ** 2 / e[~sparse]))
    cells = int(np.sum(~sparse))
    if sparse.any():
        x2 += (c[sparse].sum() - e[sparse].sum()) ** 2 / max(e[sparse].sum(), 1e-12)
        cells += 1
    p = _chi2_upper_p(x2, cells - 1)
    assert p > 1.0 - (1.0 - ALPHA) ** (1.0 / len(WIDTHS)), f"chi^2 = {x2:.1f} on {cells - 1} dof, p = {p:.2g}"


@pytest.mark.parametrize("B_l", [0.005, 0.3, 50.0])
def test_beam_intensity_integrates_to_power(plugins, B_l):
    """Irradiance at unit distance, integrated over the directions around the source, is the power."""
    axis = np.array([0.2, 0.9, -0.3]) / np.linalg.norm([0.2, 0.9, -0.3])
    src = np.array([1.0, -2.0, 0.5])
    beam = mi.load_dict({"type": "beamshaft_beam", "position": src.tolist(), "direction": axis.tolist(),
                         "B_l": B_l, "power": 2.5})
    th, w = _theta_grid(B_l, 1500)
    it = mi.Interaction3f()
    total = 0.0
    for t, wt in zip(th, w):
        it.p = mi.Point3f(*(src + 1.0 * _direction(t, 1.3, axis)))  # a point at unit distance in direction w
        ds, val = beam.sample_direction(it, mi.Point2f(0.5, 0.5))
        assert ds.delta and ds.pdf == 1.0 and abs(ds.dist - 1.0) < 1e-5
        total += val[0] * 2.0 * math.pi * math.sin(t) * wt
    assert total == pytest.approx(2.5, rel=2e-4)
