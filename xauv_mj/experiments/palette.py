"""The one palette of the plants: the same colour for a plant in every figure and every video.

The colours read on the white of a figure and on the dark water of a video alike; the desired
path is green and the solid vehicle keeps the model's yellow hull in the videos.
"""

from __future__ import annotations

# plant: (rgb, name)
PLANT_COLOURS = {
    "mujoco": ((1.0, 0.45, 0.1), "orange"),
    "mujoco-6dof": ((0.1, 0.65, 0.95), "blue"),
    "paper": ((0.85, 0.2, 0.75), "magenta"),
}
_SPARE = (((0.45, 0.45, 0.45), "grey"), ((0.6, 0.55, 0.1), "olive"), ((0.55, 0.35, 0.95), "violet"))


def plant_colour(plant: str, index: int = 0) -> tuple[tuple[float, float, float], str]:
    """(rgb, name) of ``plant``'s colour (a spare one by ``index`` for a name outside the palette)."""
    return PLANT_COLOURS.get(plant, _SPARE[index % len(_SPARE)])
