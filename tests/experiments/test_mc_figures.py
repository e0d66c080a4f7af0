"""The Monte Carlo's figures as a newcomer reads them: tick labels that do not collide, failed
episodes shown and diverged ones counted."""

import numpy as np
import pytest

from xauv_mj.experiments import mc_figures


def _row(seed, ave, status="ok", largest=0.1):
    top = None if status == "diverged" else 3.0 * ave
    return dict(
        plant="mujoco", task="uncertain", policy="auto", seed=seed, status=status, AVE=ave, MAX=top,
        largest_perturbation=largest,
    )  # fmt: skip


@pytest.fixture
def groups():
    rng = np.random.default_rng(3)
    rows = [_row(k, float(a)) for k, a in enumerate(10 ** rng.uniform(-2.5, -0.5, 40))]  # 0.3..30 cm
    rows.append(_row(40, 2.0, status="ok"))  # MAX 6 m: beyond a hull length, a failure
    rows.append(_row(41, 1.0, status="diverged"))
    return mc_figures.groups_of(rows)


def _labels(fig, axis):
    """(text, bounding box) of the visible tick labels of ``axis``, drawn."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    low, high = sorted(axis.get_view_interval())
    return [
        (t.get_text(), t.get_window_extent(renderer))
        for tick, t in ((tick, tick.label1) for tick in axis.get_major_ticks() + axis.get_minor_ticks())
        if t.get_visible() and t.get_text() and low <= tick.get_loc() <= high
    ]


def _no_overlap(labels):
    boxes = sorted((box for _, box in labels), key=lambda b: b.x0)
    return all(a.x1 <= b.x0 for a, b in zip(boxes, boxes[1:]))


def test_the_cdf_labels_its_log_axis_1_2_5_as_plain_numbers_apart(groups):
    fig = mc_figures.cdf_figure(groups)
    labels = _labels(fig, fig.axes[0].xaxis)
    texts = [text for text, _ in labels]
    assert set(texts) <= {"0.1", "0.2", "0.5", "1", "2", "5", "10", "20", "50", "100", "200", "500"}
    assert len(texts) >= 5 and _no_overlap(labels)  # 0.3..200 cm: at least 0.5 .. 100


def test_the_perturbation_figure_marks_failures_and_counts_what_it_cannot_show(groups):
    fig = mc_figures.perturbation_figure(groups)
    ax = fig.axes[0]
    assert ax.get_title() == "1 diverged episode(s) not shown (no error to plot)"
    labels = ax.get_legend_handles_labels()[1]
    assert labels == ["auto (mujoco, uncertain)", "auto (mujoco, uncertain): failed (1)"]
    failed = ax.collections[1]
    assert failed.get_offsets().tolist() == [[10.0, 600.0]]  # the failure at its MAX, 6 m, in cm
    assert _no_overlap(_labels(fig, ax.xaxis))
