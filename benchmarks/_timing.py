"""Timing helper shared by the benchmark scripts (best of several runs, one process)."""
import math
import time


def best_of(fn, repeat=3, budget=1.0, max_repeat=10):
    """(best wall time in s, last result) of at least ``repeat`` calls of ``fn()``.

    Cheap calls are repeated up to ``max_repeat`` times while the total stays
    below ``budget`` seconds: the machine's cores are shared, and the best of
    more samples is less noisy.
    """
    best, out, spent, n = math.inf, None, 0.0, 0
    while n < repeat or (spent < budget and n < max_repeat):
        t = time.perf_counter()
        out = fn()
        dt = time.perf_counter() - t
        best, spent, n = min(best, dt), spent + dt, n + 1
    return best, out


def publish(path, res, plot, write_readme, readme_section, *, quick=False, for_figures=None,
            **json_options):
    """The end of a benchmark run: ``res`` to the JSON ``path`` (``json_options`` for
    ``json.dump``), the figure beside it (``plot(res, png)``), the README section unless
    ``quick``, and the section and the wall time on stdout.  ``for_figures`` maps the
    stored JSON form to what the figure and the README read (default: the same)."""
    import json
    import os
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:
        json.dump(res, fh, **json_options)
    res = res if for_figures is None else for_figures(res)
    plot(res, os.path.splitext(path)[0] + ".png")
    if not quick:
        write_readme(res)
    print(readme_section(res))
    print(f"wrote {path} ({res['total_seconds']:.0f} s)")
    return 0


def replace_readme_section(readme, begin, end, section):
    """Put ``section`` (which starts with the ``begin`` marker and ends with the ``end`` one and
    a newline) into the file ``readme`` in place of the old one, or append it."""
    with open(readme) as fh:
        text = fh.read()
    b, e = text.find(begin), text.find(end)
    if b >= 0 and e > b:
        text = text[:b] + section + text[e + len(end) + 1:]
    else:
        text = text.rstrip("\n") + "\n\n" + section
    with open(readme, "w") as fh:
        fh.write(text)
