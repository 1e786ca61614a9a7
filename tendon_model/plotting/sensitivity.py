"""The sensitivity figure: Sobol indices with their confidence intervals, read from the stored parquet.

One panel per output (rows) and design (columns): per parameter, the total index ST and the
first-order index S1 as horizontal bars with their bootstrap confidence intervals, sorted by
ST (largest on top). Written by ``tendon sensitivity`` from ``RESULTS/sensitivity/<name>.parquet``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .style import new_figure, save_figure, styled

__all__ = ["sensitivity_figure"]

OUTPUT_LABELS = {
    "fte": "FTE at design q",
    "fte_min": "worst FTE over the stroke",
    "contact_min": "contact margin over the stroke",
}


@styled
def sensitivity_figure(parquet, stem) -> list[Path]:
    """Draw ``parquet`` (rows of :func:`tendon_model.studies.sensitivity.result_frame`) to ``stem``.png/.svg.

    ``stem``.sources.json records the sha256 of ``parquet`` (as a path relative to the results
    folder, the parent of ``stem``'s folder): the report embeds the figure only while the parquet
    is unchanged. It is removed before drawing and written after, so a figure drawn only in part
    is never taken for a current one.

    Returns
    -------
    list of Path
        The files written.
    """
    from ..reports.report import data_sources, write_sources

    stem = Path(stem)
    stem.with_name(stem.name + ".sources.json").unlink(missing_ok=True)
    sources = data_sources(stem.parent.parent, [parquet])  # hashed before it is read
    try:
        frame = pd.read_parquet(parquet)
    except Exception as exc:  # pyarrow's errors do not name the file
        raise ValueError(f"{parquet}: not a readable sensitivity table ({exc})") from None
    outputs = list(dict.fromkeys(frame["output"]))
    designs = list(dict.fromkeys(frame["design"]))
    n_params = frame["parameter"].nunique()
    fig, axes = new_figure(3.2 * len(designs) + 0.6, (0.22 * n_params + 0.9) * len(outputs), len(outputs), len(designs))
    for r, output in enumerate(outputs):
        for c, design in enumerate(designs):
            ax = axes[r][c]
            part = frame[(frame["output"] == output) & (frame["design"] == design)].sort_values("ST")
            y = np.arange(len(part))
            ax.barh(y + 0.2, part["ST"], height=0.4, xerr=part["ST_conf"], label="ST (total)", color="#4c72b0")
            ax.barh(y - 0.2, part["S1"], height=0.4, xerr=part["S1_conf"], label="S1 (first order)", color="#dd8452")
            ax.set_yticks(y, part["parameter"], fontsize=7)
            ax.set_xlim(-0.05, 1.05)
            ax.axvline(0, color="0.5", lw=0.5)
            std = float(part["output_std"].iloc[0]) if len(part) else float("nan")
            ax.set_title(f"{design}: {OUTPUT_LABELS.get(output, output)}\n(sd {std:.3g})", fontsize=8)
            if r == len(outputs) - 1:
                ax.set_xlabel("Sobol index")
    axes[0][0].legend(fontsize=7, loc="lower right")
    stem.parent.mkdir(parents=True, exist_ok=True)
    files = save_figure(fig, stem)
    write_sources(stem, sources)
    return files
