"""Nam & Yi's fuzzy reference generator (section 2.2.2, Table 2).

Two inputs, the lower link's angle from the vertical (θ1 − 90°) and joint 2's
angle θ2, seven triangular sets each (NL NM NS ZO PS PM PL); one output, the
reference θ2d for the virtual link that the nonlinear feedback compensator
(eqs. 12-14) tracks, seven sets; 49 rules (Table 2 as SPEC section 2 reads it);
centroid ("무게 중심법") defuzzification over the fired rules.

Choices where the paper is silent (documented, all selectable)
---------------------------------------------------------------
* **Set placement.**  "Isosceles triangles, denser at the sides than in the
  centre" (inputs), "the centre wider than the sides" (output).  Centres on the
  normalized universe [−1, 1] at 0, ±0.5, ±0.8, ±1 (spacings 0.5, 0.3, 0.2);
  each triangle's feet are at its neighbours' centres, so the sets form a
  partition of unity and at most two sets of each input fire, i.e. at most four
  rules (the paper: "from the four results").  Strictly isosceles triangles with
  these unequal spacings would either leave gaps (nothing fires) or let three
  sets overlap (nine rules); the outer sets NL, PL and ZO are isosceles.
* **Universes of discourse** (not printed): θ1 − 90° over ±10° (the ankle stop:
  link 1 cannot go further) and θ2 over ±25°: the paper calls its start
  (θ1 = 100°, θ2 = −25°) "a large initial angle (PL, NL)", which puts
  θ1 = +10° at PL and θ2 = −25° at NL.  The output θ2d is a reference for the
  same upper link and gets the same ±25°.  Inputs outside are clamped to the
  universe edge.  Note a consequence of Table 2: in the θ1 = PL column the
  largest output is NM and (PL, NL) gives ZO, so the fuzzy surface's fixed
  point θ2 = θ2d(+10°, θ2) lies near −0.8·25° = −20°; holding link 1 just off
  the stop at +10° statically needs the virtual link at about −29° (moment
  balance about the ankle with Table 1's masses), so leaving the stop relies
  on the dynamics (the reaction of accelerating link 2), not on a static lean.
* **Inference and defuzzification.**  ``defuzz="centroid"`` (default): Mamdani
  min for AND, each fired rule clips its output set, max aggregation, centroid
  of the aggregate (numerical, 801 points).  ``defuzz="weighted"``: the
  firing-strength weighted mean of the fired rules' output centres (centre of
  sets), the cheaper reading of "centroid over the four results".
"""
from __future__ import annotations

import math

import numpy as np

LABELS = ("NL", "NM", "NS", "ZO", "PS", "PM", "PL")  # ascending order of the sets

#: Table 2 as printed (SPEC section 2): rows θ2 = PL … NL, columns θ1 = PL … NL;
#: the lost first-row label is PL and the last row's "NP" is NL.
TABLE2_ORDER = ("PL", "PM", "PS", "ZO", "NS", "NM", "NL")
TABLE2 = (
    # θ1:  PL    PM    PS    ZO    NS    NM    NL
    ("NS", "NS", "NM", "NL", "NL", "NS", "ZO"),  # θ2 = PL
    ("NS", "NS", "NM", "NM", "NS", "ZO", "PS"),  # θ2 = PM
    ("NM", "NM", "NM", "NS", "ZO", "PS", "PM"),  # θ2 = PS
    ("NM", "NM", "NS", "ZO", "PS", "PM", "PM"),  # θ2 = ZO
    ("NM", "NS", "ZO", "PS", "PS", "PM", "PM"),  # θ2 = NS
    ("NS", "ZO", "PS", "PM", "PM", "PS", "PS"),  # θ2 = NM
    ("ZO", "PS", "PL", "PL", "PM", "PS", "PS"),  # θ2 = NL
)

DEFAULT_HALF_CENTRES = (0.5, 0.8, 1.0)     # normalized centres of S, M, L
DEFAULT_THETA1_RANGE_DEG = 10.0            # the ankle stop
DEFAULT_THETA2_RANGE_DEG = 25.0
DEFAULT_OUTPUT_RANGE_DEG = 25.0


def rule_table() -> dict[tuple[str, str], str]:
    """The 49 rules as ``{(θ1 label, θ2 label): θ2d label}``."""
    return {(t1, t2): TABLE2[i][j] for i, t2 in enumerate(TABLE2_ORDER) for j, t1 in enumerate(TABLE2_ORDER)}


class TriangularSets:
    """Seven triangular fuzzy sets NL … PL on ±``half_range``.

    Parameters
    ----------
    half_range : float
        Universe half-width (the units of the variable, here rad).
    half_centres : three floats in (0, 1], increasing
        Normalized centres of S, M, L (the negative side mirrors them).
    """

    def __init__(self, half_range: float, half_centres=DEFAULT_HALF_CENTRES):
        hc = tuple(float(c) for c in half_centres)
        if not (math.isfinite(half_range) and half_range > 0):
            raise ValueError(f"half_range must be a finite number > 0, got {half_range!r}")
        if len(hc) != 3 or not (0 < hc[0] < hc[1] < hc[2] <= 1):
            raise ValueError(f"half_centres must be three increasing numbers in (0, 1], got {half_centres!r}")
        self.half_range = float(half_range)
        self.centres = half_range * np.array([-hc[2], -hc[1], -hc[0], 0.0, hc[0], hc[1], hc[2]])
        c = self.centres
        # feet at the neighbours' centres; the outer sets are isosceles
        self.left = np.concatenate([[c[0] - (c[1] - c[0])], c[:-1]])
        self.right = np.concatenate([c[1:], [c[-1] + (c[-1] - c[-2])]])

    def membership(self, x) -> np.ndarray:
        """Degrees of membership, shape ``x.shape + (7,)``; no clamping."""
        x = np.asarray(x, float)[..., None]
        c, lo, hi = self.centres, self.left, self.right
        up = (x - lo) / (c - lo)
        down = (hi - x) / (hi - c)
        return np.clip(np.minimum(up, down), 0.0, 1.0)

    def fuzzify(self, x: float) -> np.ndarray:
        """Membership of one input value clamped to the universe, shape (7,)."""
        return self.membership(min(max(float(x), self.centres[0]), self.centres[-1]))

    def fuzzify_rows(self, x) -> np.ndarray:
        """:meth:`fuzzify` for an (n,) array of input values, shape (n, 7)."""
        return self.membership(np.minimum(np.maximum(np.asarray(x, float), self.centres[0]), self.centres[-1]))


class FuzzyReference:
    """Table 2's fuzzy controller: (θ1 − 90°, θ2) in rad → θ2d in rad.

    Parameters
    ----------
    theta1_range_deg, theta2_range_deg, output_range_deg : float
        Universe half-widths (see the module docstring for the defaults' reasons).
    half_centres : three floats
        Normalized centres of the S, M, L sets (inputs and output alike).
    defuzz : {"centroid", "weighted"}
        Mamdani centroid (default) or weighted mean of fired output centres.
    n_grid : int
        Points of the output grid for the centroid integral.
    """

    def __init__(self, theta1_range_deg=DEFAULT_THETA1_RANGE_DEG, theta2_range_deg=DEFAULT_THETA2_RANGE_DEG,
                 output_range_deg=DEFAULT_OUTPUT_RANGE_DEG, half_centres=DEFAULT_HALF_CENTRES,
                 defuzz="centroid", n_grid=801):
        if defuzz not in ("centroid", "weighted"):
            raise ValueError(f"defuzz must be 'centroid' or 'weighted', got {defuzz!r}")
        if not (isinstance(n_grid, int) and n_grid >= 51):
            raise ValueError(f"n_grid must be an int >= 51, got {n_grid!r}")
        for name, v in (("theta1_range_deg", theta1_range_deg), ("theta2_range_deg", theta2_range_deg),
                        ("output_range_deg", output_range_deg)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite number > 0, got {v!r}")
        self.in1 = TriangularSets(math.radians(theta1_range_deg), half_centres)
        self.in2 = TriangularSets(math.radians(theta2_range_deg), half_centres)
        self.out = TriangularSets(math.radians(output_range_deg), half_centres)
        self.defuzz = defuzz
        idx = {lab: k for k, lab in enumerate(LABELS)}
        # consequent index [i1, i2] with inputs in ascending label order
        self.consequent = np.empty((7, 7), dtype=int)
        for (l1, l2), lo in rule_table().items():
            self.consequent[idx[l1], idx[l2]] = idx[lo]
        self.grid = np.linspace(self.out.left[0], self.out.right[-1], n_grid)
        self.grid_mu = self.out.membership(self.grid)  # (n_grid, 7)
        self._grid_mu_t = np.ascontiguousarray(self.grid_mu.T)   # (7, n_grid): one output set per row

    def fired(self, dtheta1: float, theta2: float):
        """The fired rules: list of (θ1 label, θ2 label, output label, strength > 0)."""
        m1, m2 = self.in1.fuzzify(dtheta1), self.in2.fuzzify(theta2)
        out = []
        for i in np.flatnonzero(m1 > 0):
            for j in np.flatnonzero(m2 > 0):
                out.append((LABELS[i], LABELS[j], LABELS[self.consequent[i, j]], float(min(m1[i], m2[j]))))
        return out

    def __call__(self, dtheta1: float, theta2: float) -> float:
        """θ2d (rad) for θ1 − 90° = ``dtheta1`` and θ2 = ``theta2`` (rad)."""
        m1, m2 = self.in1.fuzzify(dtheta1), self.in2.fuzzify(theta2)
        i1, i2 = np.flatnonzero(m1 > 0), np.flatnonzero(m2 > 0)
        w = np.minimum(m1[i1][:, None], m2[i2][None, :]).ravel()
        k = self.consequent[np.ix_(i1, i2)].ravel()
        if self.defuzz == "weighted":
            return float(w @ self.out.centres[k] / w.sum())
        agg = np.max(np.minimum(self.grid_mu[:, k], w[None, :]), axis=1)
        return float(agg @ self.grid / agg.sum())

    def rows(self, dtheta1, theta2) -> np.ndarray:
        """:meth:`__call__` for (n,) arrays of inputs: θ2d (n,), rad, each entry equal to the scalar call.

        At most two adjacent sets of each input fire, so each row has four rule slots (the lower fired set
        of each input and its upper neighbour, in the scalar call's order); a slot whose set did not fire
        has strength 0 and adds exact zeros to the sums (the stacked products equal the scalar ones bit for
        bit, tests/test_baselines_batched.py).
        """
        m1, m2 = self.in1.fuzzify_rows(dtheta1), self.in2.fuzzify_rows(theta2)
        n = len(m1)
        r = np.arange(n)[:, None]
        i1, i2 = (np.argmax(m > 0, axis=1)[:, None] + np.arange(2)[None, :] for m in (m1, m2))   # (n, 2)
        w1, w2 = (np.where(i < 7, m[r, np.minimum(i, 6)], 0.0) for m, i in ((m1, i1), (m2, i2)))
        i1, i2 = np.minimum(i1, 6), np.minimum(i2, 6)
        w = np.minimum(w1[:, :, None], w2[:, None, :]).reshape(n, 4)
        k = self.consequent[i1[:, :, None], i2[:, None, :]].reshape(n, 4)
        if self.defuzz == "weighted":
            return (w[:, None, :] @ self.out.centres[k][:, :, None])[:, 0, 0] / w.sum(axis=1)
        mu = self._grid_mu_t                                    # (7, n_grid)
        agg = np.minimum(mu[k[:, 0]], w[:, 0, None])
        clipped = np.empty_like(agg)
        for j in range(1, 4):
            np.take(mu, k[:, j], axis=0, out=clipped)
            np.minimum(clipped, w[:, j, None], out=clipped)
            np.maximum(agg, clipped, out=agg)
        return (agg[:, None, :] @ self.grid[:, None])[:, 0, 0] / agg.sum(axis=1)
