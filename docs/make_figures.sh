#!/usr/bin/env bash
# Regenerates the paper's Figures 1 to 6 from fixtures/paper/ into docs/figures/.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cd "$root"
cargo build --release --locked -q
rm_bin=target/release/ratmotion
p=fixtures/paper
out=docs/figures
fig() { # name, main spec, comparison spec, view
  "$rm_bin" preview --motion "$2" --compare "$3" --view "$4" --size 900x600 -o "$out/$1.png"
}
fig fig1 $p/fig1a.json $p/fig1b.json front
fig fig2 $p/fig2a.json $p/fig2b.json front
fig fig3 $p/fig3a.json $p/fig3b.json front
fig fig4 $p/fig4.json $p/fig1a.json front
fig fig5 $p/fig5.json $p/fig2a.json front
fig fig6 $p/fig6.json $out/fig6_real_weights.json front
"$rm_bin" plot --motion $p/fig1a.json --compare $p/fig1b.json --point 1 1 1 -o "$out/fig1_speed.svg"
"$rm_bin" plot --motion $p/fig3a.json --compare $p/fig3b.json --point 1 1 1 -o "$out/fig3_speed.svg"
echo "wrote $(ls "$out" | wc -l) files to $out"
