"""First pressure solve of the dam break against the FEM reference (docs/pressure.md).

    python docs/scripts/pressure_table.py > table.md

Relative L2 error of the SPH pressure at the fluid particles, scaled by rho g H,
for the square column and the 2:1 Zhou column, at dx = H/40 and H/80.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tests"))
from pressure_cases import dam_break_error  # noqa: E402
from fem_reference.poisson import dam_break_reference  # noqa: E402

COLUMNS = {"square 1 x 1": (1.0, 1.0), "Zhou 1.2 x 0.6": (0.6, 1.2)}
VARIANTS = [
    ("consistent", "paper", "quadratic", None),
    ("consistent", "fm11", "quadratic", None),
    ("consistent", "paper", "linear", None),
    ("consistent", "paper", "linear", 0.5),  # the solver's defaults
    ("consistent", "paper", "quadratic", 0.5),
    ("consistent", "fm11", "quadratic", 0.5),
    ("standard", "-", "linear", None),
]


def main():
    print("| column | operators | weight | wall gradient | surface | h/dx | H/40 L2 | H/80 L2 | H/80 max | Krylov its (H/80) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, (H, L) in COLUMNS.items():
        ref = dam_break_reference(H, L)
        for scheme, weight, wall_gradient, surface in VARIANTS:
            for h_over_dx in (2.0, 2.5, 3.0):
                kw = dict(h_over_dx=h_over_dx, scheme=scheme, weight="paper" if weight == "-" else weight,
                          boundary_gradient=wall_gradient, surface_distance=surface)
                e40, _ = dam_break_error(H, L, 40, ref, **kw)
                e80, info = dam_break_error(H, L, 80, ref, **kw)
                cond = "p = 0" if surface is None else f"extrapolated {surface} dx"
                print(f"| {name} | {scheme} | {weight} | {wall_gradient} | {cond} | {h_over_dx} | "
                      f"{100 * e40['l2']:.3f}% | {100 * e80['l2']:.3f}% | {100 * e80['max']:.2f}% | {info.iterations} |",
                      flush=True)


if __name__ == "__main__":
    main()
