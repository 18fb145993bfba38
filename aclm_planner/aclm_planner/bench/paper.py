"""The paper's published benchmark numbers ([P] Section V, transcribed in docs/ALGORITHM.md 9.2-9.4).

All risks in seconds (sigma_a at kappa-bar = 1 unless noted), runtimes in milliseconds;
C/C++ on an Apple M2, 1000 cases per campaign, wind 7 kt from 290 deg. Statistic rows are
``(min, max, mean, median, std)``.
"""
from __future__ import annotations

__all__ = ["PAPER", "STAT_KEYS", "SITE_IDENTS", "paper_campaign"]

STAT_KEYS = ("min", "max", "mean", "median", "std")

_AIRSPACE = {
    "cases": 1000,
    "search_failures": 18,
    "dubins_failures": 7,
    "converged": 975,
    "unsolved": 0,
    # epsilon rule on sigma_a, converged cases
    "comparable": 259,
    "significant": 716,
    "search_better": 621,
    "dubins_better": 95,
    "search_better_pct": 87.0,
    "best_site_converged": 760,
    "risk": {
        "sigma_a": {
            "best_site": {"n": 760, "search": (0.0, 45.91, 3.37, 0.08, 7.23),
                          "dubins": (0.0, 86.87, 6.28, 0.55, 13.11)},
            "multiple_sites": {"n": 975, "search": (0.0, 49.26, 3.93, 0.13, 7.76),
                               "dubins": (0.0, 88.93, 8.13, 0.738, 15.05)},
        },
    },
    # the kappa-bar = 0.014 rows as published (the rows above divided by 0.014)
    "risk_kappa_0014": {
        "best_site": {"search": (0.0, 3278.94, 240.91, 5.83, 516.71),
                      "dubins": (0.0, 6205.17, 448.24, 39.30, 936.38)},
        "multiple_sites": {"search": (0.0, 3518.87, 280.63, 9.44, 554.16),
                           "dubins": (0.0, 6352.14, 580.83, 52.698, 1074.97)},
    },
    "runtime_ms": {"best_site": (24.0, 27668.0, 2895.0, 1336.0, 4650.0),
                   "multiple_sites": (20.0, 263513.0, 15751.0, 1940.0, 32387.0)},
    "useful_within_t_max_pct": 62.0,
    "landing_sites": {"DCA": 278, "Fort Belvoir/DAA": 151, "College Park": 314, "Freeway": 32, "Potomac": 121,
                      "Andrews": 104},
}

_JOINT = {
    "cases": 1000,
    "search_failures": 30,
    "dubins_failures": 7,
    "converged": 963,
    # epsilon rule on sigma_t; the paper gives only the search-better count and share
    "comparable": None,
    "significant": None,
    "search_better": 697,
    "dubins_better": None,
    "search_better_pct": 72.0,
    "best_site_converged": 730,
    "comparison": {
        "sigma_g": {"comparable": 37, "search_better": 559, "dubins_better": 367, "search_better_pct": 60.0},
        "sigma_a": {"comparable": 240, "search_better": 645, "dubins_better": 78, "search_better_pct": 89.0},
        "sigma_t": {"comparable": None, "search_better": 697, "dubins_better": None, "search_better_pct": 72.0},
    },
    "risk": {
        "sigma_t": {
            "best_site": {"n": 730, "search": (0.38, 52.38, 10.28, 6.88, 10.04),
                          "dubins": (0.27, 91.70, 13.72, 8.39, 14.92)},
            "multiple_sites": {"n": 963, "search": (0.38, 52.38, 11.86, 8.00, 10.53),
                               "dubins": (0.27, 91.70, 16.82, 10.154, 17.46)},
        },
    },
    "runtime_ms": {"best_site": (25.0, 54715.0, 9020.0, 3862.0, 11164.0),
                   "multiple_sites": (25.0, 366465.0, 29673.0, 7957.0, 50602.0)},
    "useful_within_t_max_pct": 36.0,
    "landing_sites": {},
}

#: The paper's landing-site names -> the FAA/ICAO idents they denote (for matching our site idents).
SITE_IDENTS: dict[str, tuple[str, ...]] = {
    "DCA": ("KDCA", "DCA"),
    "Fort Belvoir/DAA": ("KDAA", "DAA"),
    "College Park": ("KCGS", "CGS"),
    "Freeway": ("W00",),
    "Potomac": ("KVKX", "VKX"),
    "Andrews": ("KADW", "ADW"),
}

#: Published numbers per campaign ("airspace" = airspace-only, "joint" = airspace + ground).
PAPER: dict[str, dict] = {"airspace": _AIRSPACE, "joint": _JOINT}


def paper_campaign(campaign: str) -> dict:
    """The published numbers of ``campaign`` ("airspace" | "joint")."""
    try:
        return PAPER[campaign]
    except KeyError:
        raise ValueError(f"unknown campaign {campaign!r} (expected 'airspace' or 'joint')") from None
