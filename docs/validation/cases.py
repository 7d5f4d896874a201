"""The validation matrix (docs/validation.md): cases x schemes x resolutions x lattices.

Failures and impact peaks at a stability limit are chance events of the particle
lattice, so each case runs as an ensemble: the regular lattice (seed 0) and lattices
moved by a seeded 1%-of-dx disorder (seeds 1, 2, ...). Every run uses the case
file's numerics, which are the solver's defaults; only dx, the scheme and the
lattice change.
"""
SCHEMES = ("implicit", "explicit")
SEEDS = {"case": range(7), "paper": range(3)}  # the regular lattice and six seeds; two at the paper's dx
CASES = {
    # case file: {resolution label: dx}
    "martin_moyce_square": {"case": 0.0019, "paper": 0.00095},  # a/30, a/60
    "martin_moyce_2to1": {"case": 0.0019},  # a/30
    "zhou_1999": {"case": 0.02, "paper": 0.0118},  # the paper's 5,200 fluid particles
    "janosi_wet_bed": {"case": 0.0063},
}
WET_BED_SEEDS = range(1)  # no digitised measurements: one lattice per scheme


def runs():
    """(case, resolution label, scheme, seed, --set values) of every run."""
    for case, resolutions in CASES.items():
        for label, dx in resolutions.items():
            seeds = WET_BED_SEEDS if case == "janosi_wet_bed" else SEEDS[label]
            for scheme in SCHEMES:
                for seed in seeds:
                    sets = [f"numerics.dx={dx}", f"numerics.scheme={scheme}"]
                    if seed:
                        sets += ["numerics.disorder=0.01", f"numerics.seed={seed}"]
                    yield case, label, scheme, seed, sets


def folder_name(case, label, scheme, seed):
    return f"{case}_{label}_{scheme}_seed{seed}"
