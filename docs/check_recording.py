"""Check a quantity in a decant recording with the Rerun SDK's own reader, pytest style.

    cargo run --release -- run recordings/catch_hold_spill.json     # writes recordings/out/catch_hold_spill.rrd
    python3 -m pytest docs/check_recording.py    # or: python3 docs/check_recording.py FILE.rrd

Needs `pip install rerun-sdk==0.36.3` (its reader, `rerun.experimental.RrdReader`, and pyarrow).
"""

import math
import os
import sys

import rerun.experimental as rrx

RECORDING = os.environ.get("DECANT_RRD", "recordings/out/catch_hold_spill.rrd")


def series(path, entity):
    """frame -> value of one logged `Scalars` entity (the README's entity contract)."""
    out = {}
    for chunk in rrx.RrdReader(path).store().stream().to_chunks():
        if chunk.entity_path != "/" + entity:
            continue
        batch = chunk.to_record_batch()
        if "frame" not in batch.schema.names:
            continue  # static rows (the series' styling)
        frames = batch.column("frame").to_pylist()
        values = batch.column("Scalars:scalars").to_pylist()
        out.update({f: v[0] for f, v in zip(frames, values)})
    return out


def test_the_bowl_keeps_the_cap_of_a_hemisphere_tilted_60_degrees():
    # The paper's scene: r = 5 cm, tilted 60 degrees it keeps the cap h = r(1 - sin 60°).
    r = 5.0
    h = r * (1 - math.sin(math.radians(60)))
    cap = math.pi * h * h * (3 * r - h) / 3
    volume = series(RECORDING, "plots/vessels/cup/volume")
    assert abs(volume[max(volume)] - cap) <= 0.1, (volume[max(volume)], cap)


def test_nothing_is_lost_on_any_frame():
    error = series(RECORDING, "plots/liquid/conservation_error")
    assert error and all(abs(e) <= 1e-9 for e in error.values())


if __name__ == "__main__":
    if len(sys.argv) > 1:
        RECORDING = sys.argv[1]
    test_the_bowl_keeps_the_cap_of_a_hemisphere_tilted_60_degrees()
    test_nothing_is_lost_on_any_frame()
    print("ok")
