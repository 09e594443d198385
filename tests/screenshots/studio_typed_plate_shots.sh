#!/bin/sh
# Screenshots of typed domains and the in-app file dialog: a typed 2 x 1 plate with two holes, typed over
# the hook (whose box is smaller than the plate), meshed whole; and the studio's own file dialog
# (what a session without an XDG desktop portal gets). Run from the repository root under a
# display, e.g.
#   xvfb-run -a -s "-screen 0 1600x1000x24" sh tests/screenshots/studio_typed_plate_shots.sh
set -eu
BIN=${BIN:-target/release/kmg-studio}
PLATE='max(drectangle(x,y,-1,1,-0.5,0.5), -dcircle(x,y,-0.4,0,0.2), -dcircle(x,y,0.4,0,0.2))'
"$BIN" --example hook --distance "$PLATE" --run --report \
    --screenshot assets/screenshots/studio-typed-plate.png
"$BIN" --example hook --distance "$PLATE" --run --file-dialog \
    --screenshot assets/screenshots/studio-file-dialog.png
