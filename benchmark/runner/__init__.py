"""The runner: from a profile to finished cells in the results store.

Plan: ``grid`` (a profile -> the ordered cells), ``cellspec`` (what a cell is, and its config.json),
``seeds`` (every seed of a cell, from its identity). Run: ``cell`` (one cell: train, evaluate, adapt,
write), ``sessions`` (adaptation sessions and their rows), ``encoder_info`` (what a TEN knows, in
train.csv), ``manifest`` (a cell's manifest.json), ``backends`` (serial, a process pool, Ray),
``user_modules`` (``run.imports``), ``torch_first`` (torch before MuJoCo's EGL). Beside: ``display``
(the live progress display and ``status``), ``render_trial`` (pictures of a logged trial) and
``outputs`` (a figures folder as one complete set). Everything the runner writes goes through
``benchmark.store``; the CLI (``benchmark.cli``) sits on top.
"""
