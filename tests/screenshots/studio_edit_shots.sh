#!/usr/bin/env bash
# Screenshots of the studio being edited, for docs/STUDIO.md: a drag in progress, a
# drag refused outside the domain, and the open File menu. Drives the real window under Xvfb
# with xdotool (apt-get install -y --no-install-recommends xvfb mesa-vulkan-drivers xdotool
# imagemagick). Not part of CI: the pointer positions assume the default 1400x900 window
# showing the hook. Usage: tests/screenshots/studio_edit_shots.sh [path/to/kmg-studio]
set -euo pipefail
bin="${1:-target/debug/kmg-studio}"
out="assets/screenshots"
export DISPLAY=:77
Xvfb :77 -screen 0 1600x1000x24 >/dev/null 2>&1 &
xvfb=$!
trap 'kill $xvfb $app 2>/dev/null || true' EXIT
sleep 2
XDG_RUNTIME_DIR="$(mktemp -d)"; chmod 700 "$XDG_RUNTIME_DIR"; XDG_DATA_HOME="$(mktemp -d)"
export XDG_RUNTIME_DIR XDG_DATA_HOME
"$bin" --example hook &
app=$!
for _ in $(seq 1 60); do sleep 1; xdotool search --name KMG >/dev/null 2>&1 && break; done
sleep 4
shot() { sleep "$2"; /usr/bin/import -window root "/tmp/$1.png"; /usr/bin/convert "/tmp/$1.png" -crop 1400x900+0+0 +repage "$out/$1.png"; }
xdotool mousemove 247 36 click 1          # Run to convergence
sleep 20
xdotool mousemove 654 331 mousedown 1     # the fixed point at the top of the arc
for i in $(seq 1 20); do xdotool mousemove $((654 + 2 * i)) $((331 + 4 * i)); sleep 0.15; done
shot studio-drag 2
xdotool mouseup 1
sleep 3
xdotool mousemove 20 12 click 1           # File
shot studio-filemenu 1.5
xdotool key Escape
xdotool mousemove 1100 700 click 1
xdotool mousemove 693 410 mousedown 1     # drag the moved point out of the domain
for i in $(seq 1 25); do xdotool mousemove 693 $((410 - 12 * i)); sleep 0.1; done
shot studio-refused 1.5
xdotool mouseup 1
