"""The paper's statements, in one catalogue: what each says (its words), what run measures
it, what counts as holding (its tolerance), and the paper's captions.  The studies
(studies.paper for Sec. II, studies.regimes for Sec. III) compute the verdicts from these;
``taichi-film reproduce`` (presets.reproduce) reads them for its report, and the window of
f_max (presets.detachment_window) for its scan.  Changing what a statement means is an edit
here, in one place.
"""
from dataclasses import dataclass

__all__ = ["PAPER_CASES", "PAPER_BOUNDARIES", "Statement", "SEC3_STATEMENTS", "EPS1_PAPER", "EPS1_TOLERANCE",
           "FORMULA_ROWS", "FORMULA_K_B", "FORMULA_TOLERANCE", "FORMULA_DELTA", "NU_C_PAPER", "NU_C_TOLERANCE",
           "NU_C_ZONE", "WEDGE_FACTOR", "WEDGE_NU", "STRIPE", "WORDS", "QUICK_NETWORK", "CAPTIONS"]

# ------------------------------------------------------------------ Sec. II: the stripe
EPS1_PAPER = 0.0032
EPS1_TOLERANCE = 0.15
#: the widths (rows) and bending stiffnesses over which the formula is tested
FORMULA_ROWS = (12, 24, 48)
FORMULA_K_B = (0.05, 0.1)
#: the formula holds if one width offset delta (rows) fits every threshold within this ...
FORMULA_TOLERANCE = 0.01
#: ... and delta is between 0 (the detached rows) and 3 (the clamped rows on each side, and one more)
FORMULA_DELTA = (0.0, 3.0)
NU_C_PAPER = 0.25
NU_C_TOLERANCE = 0.05
#: the widest zone of nu where either mode may come first (the modes are degenerate at nu_c)
NU_C_ZONE = 0.1
#: "a rather small wedge": the symmetric pattern's range, from its lowest strain to the first
#: undulating one above it, spans at most this factor in eps at every nu >= WEDGE_NU
WEDGE_FACTOR = 1.75
WEDGE_NU = 0.05

#: the stripe's statements: id -> the points (nu, eps/eps1, the class the statement wants)
STRIPE = {
    "sec2.eps2": ((1 / 3, 6.25, "euler"), (1 / 3, 7.5, "undulating")),
    "sec2.symmetric": ((0.075, 4.0, "euler"), (0.075, 4.7, "varicose")),
    "sec2.wrinkle": ((0.075, 6.9, "undulating"),),
    "sec2.deep": ((0.0, 4.37, "varicose_deep"),),
}
WORDS = {
    "sec2.eps2": "the instability of the Euler column corresponds to a non-symmetric pattern for nu > nu_c ~ 0.25 "
                 "(nu = 1/3; eps2/eps1 ~ 6.5)",
    "sec2.symmetric": "... whereas it corresponds to a symmetric one for nu < nu_c (nu = 0.075)",
    "sec2.wrinkle": "for sufficiently large values of eps the undulated wrinkle pattern is observed always to be the "
                    "stable one (Fig. 4e)",
    "sec2.deep": "deep valleys interrupting the normal sequence of small hills and shallow valleys (Fig. 5c, nu = 0)",
}


# ------------------------------------------------------------------ Sec. III: delamination
#: the paper's five cases of Sec. III: figure -> (eps, k_h, the paper's class, its end time)
PAPER_CASES = {
    "Fig. 6": (0.09, 1.0, "almost_complete", 2e5),
    "Fig. 7": (0.085, 1.0, "halted_blister", 2e5),
    "Fig. 8": (0.09, 0.01, "polygonal_network", 1.8e4),
    "Fig. 9": (0.07, 0.01, "branching_network", 1e5),
    "Fig. 10": (0.065, 0.01, "single_cord", 1.4e4),
}


#: the boundaries the paper states (eps, k_h): no growth below 0.065 at k_h = 0.01
#: (Fig. 10's text), the sharp change from Fig. 7 to Fig. 6 between 0.085 and 0.09
PAPER_BOUNDARIES = ((0.0625, 0.01), (0.0875, 1.0))


@dataclass(frozen=True)
class Statement:
    """One of the paper's statements of Sec. III, as a run and the class it must give."""

    eps: float
    k_h: float
    #: the end time of the window scan's run (tau)
    end_tau: float
    #: the class the paper's words mean (``"spreading"``: not halted, still growing)
    wanted: str
    #: the paper's words
    words: str


#: the six statements of Sec. III that one detachment factor must reproduce.  End times:
#: the paper's for Figs. 8 and 10 and below Fig. 10; Fig. 9's third snapshot (its
#: branches close into polygons later on a small box); 2e4 for the stiff substrate,
#: where a halt happens by tau ~ 5,000 and the spreading of Fig. 6 is well under way
SEC3_STATEMENTS = {
    "Fig. 6": Statement(0.09, 1.0, 2e4, "spreading", "the film delaminates almost completely"),
    "Fig. 7": Statement(0.085, 1.0, 2e4, "halted_blister",
                        "after the delamination of a small region near the original defect, the evolution stopped "
                        "completely"),
    "Fig. 8": Statement(0.09, 0.01, 1.8e4, "polygonal_network", "a pattern of polygons bounded by undulated wrinkles"),
    "Fig. 9": Statement(0.07, 0.01, 3.5e4, "branching_network", "the branching of the undulated blisters reduces"),
    "Fig. 10": Statement(0.065, 0.01, 1.4e4, "single_cord",
                         "a single one dimensional delaminated region (a telephone cord)"),
    "below": Statement(0.06, 0.01, 1.4e4, "no_growth",
                       "for lower values of eps the original blister is not able to grow at all"),
}

#: --quick's tolerance for Fig. 8: on 120 x 120 the network closes one or two attached islands,
#: and the classifier's polygonal/branching boundary moves with the seed there (docs/ensembles.md:
#: 4 of 5 seeds polygonal at eps = 0.09), so a branching network over this share of the film holds
QUICK_NETWORK = {"Fig. 8": 0.5}
#: the paper's captions (Figs. 6-10 abridged to their times)
CAPTIONS = {
    "Fig. 2": "The nu-eps parameter space, with the different sectors in which different qualitative behavior is "
              "observed. The lines separating different regimes were obtained by doing independent simulation at "
              "different point of the eps-nu plane.",
    "Fig. 3": "The buckled configuration of the stripe, for nu = 1/3, and eps/eps1 = 6.25, 7.5, 9.4, 12.5, and 25, "
              "respectively from (a) to (e).",
    "Fig. 4": "Same as Fig. 3 for nu = 0.075, and eps/eps1 = 4.0, 4.7, 5.6, 6.25, and 6.9.",
    "Fig. 5": "Same as Fig. 3 for nu = 0, and eps/eps1 = 3.12, 3.75, 4.37, 6.25, and 6.9.",
    "Fig. 6": "Temporal evolution of the delaminated regions for eps = 0.09, k_b/(k_s l0^2) = 0.05, "
              "f_max/(k_s l0) = 0.03, and k_h = k_s ... tau = 5e3, 2e4, 3.5e4, and 2e5.",
    "Fig. 7": "Same as Fig. 6 for eps = 0.085, and k_h = k_s, at times tau = 5e3, 2e4, 3.5e4, and 2e5. Note in "
              "particular that the last panel shows a stable configuration in which the film does not delaminate "
              "further.",
    "Fig. 8": "Same as Fig. 6 for eps = 0.09, k_h = k_s/100, at times tau = 1.2e3, 3e3, 5.4e3, and 1.8e4.",
    "Fig. 9": "Same as Fig. 6 for eps = 0.07, k_h = k_s/100, at times tau = 2.4e3, 5.4e3, 3.5e4, and 1e5.",
    "Fig. 10": "Same as Fig. 6 for eps = 0.065, k_h = k_s/100, at times tau = 6e2, 3.6e3, 8.4e3, and 1.4e4. The "
               "curvature observed is due to a residual effect of the triangular lattice that defines the model.",
    "below": "(the text below Fig. 10) For lower values of eps (not shown) the original blister is not able to "
             "grow at all. Here eps = 0.06, k_h = k_s/100, at Fig. 10's times.",
}
