"""The claims as data: each claim's words, its test and the methods it names, bound to a check.

This is the one place the claims name methods: the paper's named comparisons (MRPL against PEARL,
MAML and the paper's baselines, MRPL and its ablations), our extension's, the two readings of the
paper's MRPL, and the baselines every method is set against at zero trial (``ZERO_TRIAL_REFERENCES``,
in the by-role section of the report, which lists every method the results hold by its role).
"""

from __future__ import annotations

from benchmark.analysis.claims import checks
from benchmark.analysis.claims.verdicts import Claim
from benchmark.analysis.table import ZERO_TRIAL_MARK

PAPER_BASELINES = ("pearl", "maml", "random-search", "he-ng", "he-dg")
"""What the paper sets MRPL against in Fig. 3b and Fig. 7."""
ALMOST_ALL_PEGS = 12
"""'Almost all' of the 14 pegs, for MRPL's zero-trial claim: at least this many."""
METHOD_READINGS: dict[str, str] = {
    "mrpl": "the text's (pi_H on the assumed goal; the demonstration reaches MRPL only through the TEN)",
    "mrpl-demo-aim": "the authors' code's (useDemo: pi_H aimed at the demonstration's goal, as HE-DG)",
}
"""The two readings of the paper's MRPL at adaptation: the method whose rows stand for MRPL in each
(the text's first, the code's second)."""
ZERO_TRIAL_REFERENCES = ("random-search", "he-dg", "he-spiral")
"""The baselines every method is set against at zero trial in the by-role section (where present):
the search that learns nothing, the controller aimed at the demonstration, and the practitioner's
spiral search around it."""


CLAIMS: tuple[Claim, ...] = (
    Claim(
        "trains-faster",
        "MRPL meta-trains faster than PEARL and MAML (sim).",
        "lower CI bound of MRPL - X > 0 for X in PEARL, MAML, on the gain in eval return over each curve's "
        "own iteration 0, averaged over the env-step range both reach (each seed's curve interpolated at 51 "
        "points): learning speed, not pi_H's head start",
        "fig3.png",
        checks.trains_faster("mrpl", "pearl", "maml"),
        about="mrpl",
    ),
    Claim(
        "converges-higher",
        "MRPL converges to a higher return than PEARL and MAML (sim).",
        "lower CI bound of MRPL - X > 0 for X in PEARL, MAML, on the final eval return",
        "fig3.png",
        checks.converges_higher("mrpl", "pearl", "maml"),
        about="mrpl",
    ),
    Claim(
        "adapts-better",
        "MRPL adapts better than every baseline with the same amount of data (sim).",
        "lower CI bound of MRPL - X > 0 for every baseline X, on the mean return over the "
        "episodes-of-data range (demonstrations + trials) both cover",
        "fig3.png",
        checks.adapts_better("mrpl", *PAPER_BASELINES),
        about="mrpl",
    ),
    Claim(
        "zero-trial",
        "MRPL's adaptation starts high: zero-trial success on unseen sim tasks.",
        f"lower CI bound of MRPL's zero-trial success rate >= {ZERO_TRIAL_MARK:.0%}",
        "fig3.png",
        checks.starts_high("mrpl"),
        about="mrpl",
    ),
    Claim(
        "demo-beginning",
        "The demonstration raises the beginning value of adaptation (sim).",
        "lower CI bound of (with demo - without) > 0 on the zero-trial return, paired per shared model, for "
        "MRPL vs MRPL-NoDemo and, when present, MRPL-NoResi vs MRPL-NoResi-NoDemo",
        "fig4.png",
        checks.higher_at(
            "first",
            "zero-trial return",
            [("mrpl", "mrpl-nodemo")],
            [("mrpl-noresi", "mrpl-noresi-nodemo")],
        ),
        about="mrpl",
    ),
    Claim(
        "residual-convergence",
        "The residual raises the converged value of adaptation (sim).",
        "lower CI bound of (residual - none) > 0 on the last-trial return, for MRPL vs MRPL-NoResi and, "
        "when present, MRPL-NoDemo vs MRPL-NoResi-NoDemo",
        "fig4.png",
        checks.higher_at(
            "last",
            "last-trial return",
            [("mrpl", "mrpl-noresi")],
            [("mrpl-nodemo", "mrpl-noresi-nodemo")],
        ),
        about="mrpl",
    ),
    Claim(
        "hand-engineered-poor",
        "Hand-engineered controllers (HE-NG, HE-DG) do poorly (sim).",
        "lower CI bound of MRPL - X > 0 for X in HE-NG, HE-DG, on the return averaged over all trials",
        "fig3.png",
        checks.higher_at("all", "return averaged over all trials", [("mrpl", "he-ng"), ("mrpl", "he-dg")]),
        about="mrpl",
    ),
    Claim(
        "pegs-curves",
        "On the 14 pegs MRPL has higher beginning and converged values than the baselines.",
        "lower CI bound of MRPL - X > 0 on both the zero-trial and the last-trial return, for X in "
        "PEARL, MAML, random search, HE-NG, HE-DG (tasks = pegs)",
        "fig7.png",
        checks.pegs_curves("mrpl", *PAPER_BASELINES),
        suite="pegs14",
        about="mrpl",
    ),
    Claim(
        "pegs-success",
        "On the 14 pegs MRPL's success rate is at least PEARL's.",
        "lower CI bound of the mean-over-pegs success rate MRPL - PEARL >= 0 (Table I's rule: the trials "
        "after each session's first insertion)",
        "table1.md",
        checks.pegs_success("mrpl", "pearl"),
        suite="pegs14",
        about="mrpl",
    ),
    Claim(
        "pegs-steps",
        "On the 14 pegs MRPL needs fewer insertion steps than PEARL.",
        "upper CI bound of the mean insertion steps MRPL - PEARL < 0 (successful trials after each "
        "session's first insertion, on the pegs where every seed of both inserted)",
        "table1.md",
        checks.pegs_steps("mrpl", "pearl"),
        suite="pegs14",
        about="mrpl",
    ),
    Claim(
        "pearl-0.6mm",
        "PEARL loses zero-trial insertion at 0.6 mm clearance.",
        f"upper CI bound of PEARL's zero-trial success on the 0.6 mm pegs < {ZERO_TRIAL_MARK:.0%} and "
        "lower CI bound of (2 mm rate - 0.6 mm rate) > 0",
        "table1.md",
        checks.loses_zero_trial_when_fine("pearl"),
        suite="pegs14",
        about="pearl",
    ),
    Claim(
        "mrpl-zero-trial-pegs",
        "MRPL achieves zero-trial insertion on almost all pegs, USB included.",
        f"the CI of the zero-trial success rate >= {ZERO_TRIAL_MARK:.0%} on at least {ALMOST_ALL_PEGS} of 14 "
        f"pegs, USB among them (refuted: below {ZERO_TRIAL_MARK:.0%} on more than {14 - ALMOST_ALL_PEGS}, "
        "or on USB)",
        "table1.md",
        checks.zero_trial_on_pegs("mrpl", ALMOST_ALL_PEGS),
        suite="pegs14",
        about="mrpl",
    ),
)


EXTENSION_CLAIMS: tuple[Claim, ...] = (
    Claim(
        "privileged-zero-trial",
        "[ours, privileged training] MRPL-Privileged's adaptation starts high: zero-trial success on unseen "
        "sim tasks.",
        f"lower CI bound of MRPL-Privileged's zero-trial success rate >= {ZERO_TRIAL_MARK:.0%}",
        "sensitivity.md",
        checks.starts_high("mrpl-privileged"),
        about="mrpl-privileged",
    ),
    Claim(
        "privileged-demo",
        "[ours, privileged training] With a task encoder that works, the demonstration raises the zero-trial "
        "success (sim).",
        "lower CI bound of the zero-trial success difference MRPL-Privileged - MRPL-Privileged-NoDemo > 0",
        "sensitivity.md",
        checks.starts_above("mrpl-privileged", "mrpl-privileged-nodemo"),
        about="mrpl-privileged",
    ),
    Claim(
        "privileged-vs-hedg",
        "[ours, privileged training] MRPL-Privileged starts higher than the controller aimed at the "
        "demonstration (HE-DG) (sim).",
        "lower CI bound of the zero-trial success difference MRPL-Privileged - HE-DG > 0",
        "sensitivity.md",
        checks.starts_above("mrpl-privileged", "he-dg"),
        about="mrpl-privileged",
    ),
    Claim(
        "spiral-matched-sooner",
        "[ours] A learned method (MRPL-Spiral) matches the spiral search's zero-trial success in fewer "
        "insertion steps (sim and pegs14).",
        "on each suite: lower CI bound of the zero-trial success difference MRPL-Spiral - HE-Spiral >= -2 "
        "points, and upper CI bound of the mean insertion step difference < 0",
        "hero.png",
        checks.matches_in_fewer_steps("mrpl-spiral", "he-spiral", ("sim", "pegs14"), 0.02),
        about="mrpl-spiral",
    ),
    Claim(
        "spiral-rises-over-trials",
        "[ours] Its success rises over adaptation trials, above the spiral search's over the same trials "
        "(MRPL-Spiral-Trials, pegs14).",
        "lower CI bound of (mean success over trials 1-7 - zero-trial success) > 0, paired per model, and "
        "of (its mean success over trials 1-7 - HE-Spiral's) > 0 (Welch: different models)",
        "sensitivity.md",
        checks.rises_over_trials("mrpl-spiral-trials", "pegs14", "he-spiral"),
        suite="pegs14",
        about="mrpl-spiral-trials",
    ),
    Claim(
        "demogoal-vs-baselines",
        "[ours] Fusing one demonstration with a residual policy, trained without simulator knowledge "
        "(MRPL-DemoGoal), beats HE-DG and the spiral search (HE-Spiral) at zero trial (sim).",
        "lower CI bound of the zero-trial success differences MRPL-DemoGoal - HE-DG > 0 and "
        "MRPL-DemoGoal - HE-Spiral > 0 (Welch: different models)",
        "sensitivity.md",
        checks.starts_above("mrpl-demogoal", "he-dg", "he-spiral"),
        about="mrpl-demogoal",
    ),
)
"""Claims about our privileged extension (not the paper's), reported apart from the paper's."""
