#!/usr/bin/env bash
# The screenshot of the generated Foxglove layout in use (docs/view.md, "A Foxglove layout"):
# `feeder-model view config/line_example.yaml --layout` served live, its layout imported into
# Lichtblick (the open fork of Foxglove Studio; its web app, pinned below) through the app's
# own "Import layout", in Debian's chromium headless (Playwright), after the plots have drawn.
#
#   scripts/lichtblick_screenshot.sh [OUT.png]     (default docs/img/view_layout_lichtblick.png)
#
# The first run builds the pinned Lichtblick web app into the cache (~1.5 GB, ~15 min on two
# cores: the source, yarn from the npm registry, its packages, a webpack development build);
# later runs reuse it and take about a minute. Prints what the app said (console errors and
# warnings, the connection's problems, each feeder's indicator) as JSON.
#
#   LICHTBLICK_CACHE=DIR   where the build lives (default ~/.cache/feeder_model/lichtblick)
#   LICHTBLICK_SRC=DIR     a git clone (or bare mirror) of Lichtblick to take the pinned commit
#                          from, instead of downloading its source archive
#   LICHTBLICK_WEB=DIR     an already built web app (a directory with index.html): no build
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
out=${1:-$root/docs/img/view_layout_lichtblick.png}
commit=9554e1e429c2c6409d4ea44d2f0e3082049f82ab   # Lichtblick 1.10.8 (its package.json)
version=1.10.8
yarn_version=3.6.3                                 # the repository's packageManager
cache=${LICHTBLICK_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/feeder_model/lichtblick}
python=${PYTHON:-$root/.venv/bin/python}
src=$cache/src
web=${LICHTBLICK_WEB:-$src/web/.webpack}
log() { echo "lichtblick_screenshot: $*" >&2; }

fetch_source() {
  mkdir -p "$src"
  if [ -n "${LICHTBLICK_SRC:-}" ]; then
    git -C "$LICHTBLICK_SRC" archive "$commit" | tar -x -C "$src"
  else
    curl -fsSL "https://github.com/Lichtblick-Suite/lichtblick/archive/$commit.tar.gz" \
      | tar -xz -C "$src" --strip-components=1
  fi
}

patch_source() {
  # The archive has Git LFS pointers instead of yarn's plugins (none is needed to build) and
  # of the app's fonts (Inter, IBM Plex Mono: the app waits for them and stays blank when they
  # do not load; the same fonts come from the npm registry's fontsource packages); yarn itself
  # comes from the npm registry (the repository expects corepack); the build skips the full
  # type check (minutes of CPU).
  local fonts=$cache/fonts assets=$src/packages/suite-base/src/styles/assets
  mkdir -p "$fonts"
  (cd "$fonts" && npm pack --silent @fontsource/inter@5.3.0 @fontsource/ibm-plex-mono@5.3.0 \
     >/dev/null && for f in *.tgz; do mkdir -p "${f%.tgz}" && tar -xzf "$f" -C "${f%.tgz}"; done)
  local inter=$fonts/fontsource-inter-5.3.0/package/files/inter-latin
  local plex=$fonts/fontsource-ibm-plex-mono-5.3.0/package/files/ibm-plex-mono-latin
  cp "$inter-400-normal.woff2" "$assets/Inter-Regular.woff2"
  cp "$inter-400-italic.woff2" "$assets/Inter-Italic.woff2"
  cp "$inter-500-normal.woff2" "$assets/Inter-Medium.woff2"
  cp "$inter-500-italic.woff2" "$assets/Inter-MediumItalic.woff2"
  cp "$inter-600-normal.woff2" "$assets/Inter-SemiBold.woff2"
  cp "$inter-600-italic.woff2" "$assets/Inter-SemiBoldItalic.woff2"
  cp "$plex-400-normal.woff2" "$assets/PlexMono.woff2"
  cp "$plex-400-italic.woff2" "$assets/PlexMono-Italic.woff2"
  cp "$plex-700-normal.woff2" "$assets/PlexMono-Bold.woff2"
  cp "$plex-700-italic.woff2" "$assets/PlexMono-BoldItalic.woff2"
  "$python" - "$src" "$cache" <<'EOF'
import re, sys
from pathlib import Path
src, cache = Path(sys.argv[1]), sys.argv[2]
rc = src / ".yarnrc.yml"
text = re.sub(r"plugins:\n(  - .*\n    .*\n)+", "", rc.read_text())
text = re.sub(r"yarnPath: .*", f"yarnPath: {cache}/yarn/package/bin/yarn.js", text)
rc.write_text(text + f"enableGlobalCache: false\ncacheFolder: {cache}/yarn-cache\n"
              "enableTelemetry: false\n")
wp = src / "packages/suite-base/webpack.ts"
text = wp.read_text()
start = text.find("      new ForkTsCheckerWebpackPlugin({")
if start >= 0:
    end = text.index("      }),\n    ],\n    node:", start) + len("      }),\n")
    wp.write_text(text[:start] + text[end:])
EOF
}

build_web() {
  log "building Lichtblick $version (commit ${commit:0:7}) in $cache: ~15 min the first time"
  [ -f "$src/package.json" ] || fetch_source
  if [ ! -f "$cache/yarn/package/bin/yarn.js" ]; then
    mkdir -p "$cache/yarn"
    (cd "$cache/yarn" && npm pack --silent "@yarnpkg/cli-dist@$yarn_version" >/dev/null \
      && tar -xzf "yarnpkg-cli-dist-$yarn_version.tgz")
  fi
  grep -q "cacheFolder: $cache/yarn-cache" "$src/.yarnrc.yml" || patch_source
  (
    cd "$src"
    export ELECTRON_SKIP_BINARY_DOWNLOAD=1 PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 \
      YARN_ENABLE_IMMUTABLE_INSTALLS=0 YARN_ENABLE_PROGRESS_BARS=0 \
      YARN_NPM_REGISTRY_SERVER=$(npm config get registry) \
      NODE_OPTIONS=--max-old-space-size=6144 TS_NODE_TRANSPILE_ONLY=true
    nice -n 15 node "$cache/yarn/package/bin/yarn.js" install >"$cache/install.log" 2>&1 \
      || { log "yarn install failed: $cache/install.log"; exit 1; }
    nice -n 15 node "$cache/yarn/package/bin/yarn.js" run web:build:dev >"$cache/build.log" 2>&1 \
      || { log "web build failed: $cache/build.log"; exit 1; }
  )
}

[ -f "$web/index.html" ] || build_web
bash "$root/scripts/setup_browser.sh"
[ -x /usr/bin/chromium ] || { log "no /usr/bin/chromium"; exit 1; }

tmp=$(mktemp -d)
view_pid=
cleanup() { [ -n "$view_pid" ] && kill "$view_pid" 2>/dev/null; wait 2>/dev/null; rm -rf "$tmp"; }
trap cleanup EXIT
PYTHONPATH=$root${PYTHONPATH:+:$PYTHONPATH} "$python" -m feeder_model.cli view \
  "$root/config/line_example.yaml" --ws-port 0 --port 0 --layout "$tmp/line_layout.json" \
  >"$tmp/view.out" 2>"$tmp/view.err" &
view_pid=$!
for _ in $(seq 600); do
  grep -q "Foxglove layout" "$tmp/view.out" 2>/dev/null && break
  kill -0 "$view_pid" 2>/dev/null || { cat "$tmp/view.err" >&2; exit 1; }
  sleep 0.2
done
ws=$(awk '/^ws:/ {print $1; exit}' "$tmp/view.out")
mkdir -p "$(dirname "$out")"
"$python" "$root/scripts/lichtblick_view.py" "$web" "$ws" "$tmp/line_layout.json" "$out"
log "wrote $out (Lichtblick $version, the layout of config/line_example.yaml on $ws)"
