#!/usr/bin/env bash
# Regenerate the README's pictures from the shipped sessions with the viewer headless.
# Needs: a release build of decant, the viewer (pip install rerun-sdk==0.36.3), Xvfb and a
# software Vulkan driver (apt-get install -y xvfb mesa-vulkan-drivers), python3 with Pillow.
# The viewer plays a recording from t = 0 and `--screenshot-to` saves the window about 1 s in,
# so scenes whose moment comes later are recorded from a time-compressed copy (said below).
# Run from the repository root: docs/screenshots.sh
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/decant-target}"
cargo build --release --quiet
decant="$CARGO_TARGET_DIR/release/decant"
out=$(mktemp -d)
trap 'rm -rf "$out"; kill "${xvfb:-0}" 2>/dev/null || true' EXIT
if [ -z "${DISPLAY:-}" ]; then
  Xvfb :99 -screen 0 1400x900x24 >/dev/null 2>&1 & xvfb=$!
  export DISPLAY=:99
  sleep 2
fi

# shot RRD PNG: a 1400 × 900 window, saved at 1050 px wide.
shot() {
  timeout 90 rerun "$1" --screenshot-to "$out/raw.png" --window-size 1400x900 >/dev/null 2>&1 || true
  python3 -c "
from PIL import Image
im = Image.open('$out/raw.png'); w, h = im.size
im.resize((1050, round(1050 * h / w))).save('$2')"
  echo "wrote $2"
}

# The accuracy plot (vector, no viewer).
"$decant" report accuracy vessels/hemisphere_r5.json vessels/cube_30.json --plot docs/accuracy.svg >/dev/null

# compressed SESSION K OUT: SESSION with every keyframe time and the frame step divided by K.
compressed() {
  python3 - "$1" "$2" "$3" <<'PY'
import json, os, sys
src, k, dst = sys.argv[1], float(sys.argv[2]), sys.argv[3]
d = json.load(open(src))
for v in d["vessels"]:
    v["shape"] = os.path.abspath(os.path.join(os.path.dirname(src), v["shape"]))
    if isinstance(v["pose"], list):
        for key in v["pose"]:
            key["t"] /= k
for f in d.get("faucets", []):
    f["start"] /= k
    f["stop"] /= k
    f["rate_cc_per_s"] *= k
d["frame_rate"] *= k
json.dump(d, open(dst, "w"))
PY
}

# The paper's scene, 12 times faster (the faucet too): the bowl tilted and spilling, about 1 s in.
compressed recordings/catch_hold_spill.json 12 "$out/catch_hold_spill.json"
"$decant" run "$out/catch_hold_spill.json" --save "$out/catch_hold_spill.rrd" >/dev/null
shot "$out/catch_hold_spill.rrd" docs/catch_hold_spill.png

# The skim session, 8 times faster: the cup lifted out full and tilted, about 1 s in.
compressed recordings/skim.json 8 "$out/skim.json"
"$decant" run "$out/skim.json" --save "$out/skim.rrd" >/dev/null
shot "$out/skim.rrd" docs/skim.png

# Swinging liquid: the spill of the carried cup happens about 1 s in.
"$decant" run recordings/swinging_carry.json --save "$out/swinging.rrd" >/dev/null
shot "$out/swinging.rrd" docs/swinging_carry.png

# The champagne tower, time-compressed: the jug tips in 0.02 s and pours for 0.6 s.
python3 - "$out/tower.json" <<'PY'
import json, os, sys
d = json.load(open("recordings/champagne_tower.json"))
for v in d["vessels"]:
    v["shape"] = os.path.abspath(os.path.join("recordings", v["shape"]))
d["vessels"][-1]["pose"] = [{"t": 0, "center": [8, 34, 0]}, {"t": 0.02, "center": [8, 34, 0], "theta": 90},
                            {"t": 0.6, "center": [8, 34, 0], "theta": 110}, {"t": 2, "center": [8, 34, 0], "theta": 110}]
d["frames"], d["frame_rate"] = 60, 60
json.dump(d, open(sys.argv[1], "w"))
PY
"$decant" run "$out/tower.json" --save "$out/tower.rrd" >/dev/null
shot "$out/tower.rrd" docs/champagne_tower.png

# The weir pour, 3.4 times faster and with gravity 3.4² times stronger (the same motion: the flow,
# driven by √g, keeps pace): the stream arcing into the glass as the hand stops, about 1 s in.
compressed recordings/weir_pour.json 3.4 "$out/weir_pour.json"
python3 - "$out/weir_pour.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["gravity"] = d.get("gravity", 980.665) * 3.4 ** 2
json.dump(d, open(sys.argv[1], "w"))
PY
"$decant" run "$out/weir_pour.json" --save "$out/weir_pour.rrd" >/dev/null
shot "$out/weir_pour.rrd" docs/weir_pour.png

# The vessel inspector on the cube: the tilt timeline plays from upright, about 30° in.
"$decant" vessel show vessels/cube_30.json --save "$out/inspector.rrd" 2>/dev/null
shot "$out/inspector.rrd" docs/inspector.png

# The shared robotics mug through the mesh form (metres, z up, cut below its rounded rim), when
# ../shared is there: the file as read, faint, beside the cavity's slabs.
mug="$(pwd)/../shared/data/meshes/pybullet/mug.obj"
if [ -f "$mug" ]; then
  printf '{"name": "mug", "mesh": "%s", "units": "m", "up": "z", "mouth": {"cut": 0.0995}}' "$mug" >"$out/mug.json"
  "$decant" vessel show "$out/mug.json" --save "$out/mug.rrd" 2>/dev/null
  shot "$out/mug.rrd" docs/mug.png
fi

# One iflow demonstration (when ../shared/data/iflow-pouring is here): the README's two commands.
demo=../shared/data/iflow-pouring/csv/demo_10.csv
if [ -f "$demo" ]; then
  "$decant" import session "$demo" --out "$out/demo_10.csv" --time time_s --position x_m,y_m,z_m --units m \
    --up z --euler roll_rad,pitch_rad,yaw_rad --order xyz --relative --offset 0,45,0 \
    --session "$out/demo_10.json" --vessel vessels/cylinder_cup.json --volume full \
    --receiver vessels/cube_30.json 2>/dev/null
  "$decant" run "$out/demo_10.json" --save "$out/demo_10.rrd" >/dev/null
  shot "$out/demo_10.rrd" docs/iflow_pour.png
else
  echo "skipped docs/iflow_pour.png: $demo is not here"
fi
