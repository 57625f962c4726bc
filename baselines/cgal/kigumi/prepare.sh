#!/usr/bin/env bash
# Prepare what baselines/cgal/kigumi/ compiles against, in OUT (a folder under build/), idempotently:
#   OUT/include  a copy of KIGUMI_DIR/include with cgal55.patch applied (CGAL 5.5 returns
#                boost::variant where kigumi, written for CGAL 6, expects std::variant);
#                the snapshot under ../shared is never edited;
#   OUT/deps     Debian's libboost1.81-dev and libfast-float-dev unpacked, not installed
#                (kigumi needs Boost >= 1.81; installing 1.81 would remove libcgal-dev,
#                which depends on Boost 1.74);
#   OUT/version  what the module reports as kigumi's version.
# Without kigumi's headers, or when the packages cannot be fetched, it says why and exits 0:
# the kigumi baseline is then not built and reports itself unavailable.
set -euo pipefail
KIGUMI_DIR=${1-}
OUT=${2:?usage: prepare.sh KIGUMI_DIR OUT}
HERE=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$OUT"
rm -f "$OUT/ready"

if [[ -z "$KIGUMI_DIR" || ! -f "$KIGUMI_DIR/include/kigumi/Boolean_region_builder.h" ]]; then
  echo "csgbench: kigumi headers not found at KIGUMI_DIR=$KIGUMI_DIR; the kigumi baseline is not built" >&2
  echo "kigumi headers not found at KIGUMI_DIR=$KIGUMI_DIR" > "$OUT/why"
  exit 0
fi

# The header copy, redone only when the snapshot or the patch changes (a re-copy would
# touch every header and recompile the module, ~100 s).
source_hash=$(cd "$KIGUMI_DIR" && find include -type f | LC_ALL=C sort | xargs sha256sum \
  | cat - "$HERE/cgal55.patch" | sha256sum | cut -c1-12)
if [[ "$(cat "$OUT/include.hash" 2>/dev/null)" != "$source_hash" ]]; then
  rm -rf "$OUT/include"
  cp -r "$KIGUMI_DIR/include" "$OUT/include"
  patch -s -p1 -d "$OUT" -i "$HERE/cgal55.patch"
  echo "$source_hash" > "$OUT/include.hash"
fi
headers_hash=$(cd "$KIGUMI_DIR" && find include -type f | LC_ALL=C sort | xargs sha256sum \
  | sha256sum | cut -c1-12)
if commit=$(git -C "$KIGUMI_DIR" rev-parse --short=12 HEAD 2>/dev/null); then
  echo "git $commit" > "$OUT/version"
else
  echo "headers sha256:$headers_hash" > "$OUT/version"
fi

if [[ ! -f "$OUT/deps/usr/include/boost/unordered/unordered_flat_set.hpp" \
      || ! -f "$OUT/deps/usr/include/fast_float/fast_float.h" ]]; then
  rm -rf "$OUT/debs" "$OUT/deps"
  mkdir -p "$OUT/debs" "$OUT/deps"
  download() { (cd "$OUT/debs" && apt-get download libboost1.81-dev libfast-float-dev >/dev/null 2>&1); }
  # A fresh machine may have no package lists yet: update them once (as root) and retry.
  if ! download && { [[ "$(id -u)" -ne 0 ]] || ! apt-get update -qq >/dev/null 2>&1 || ! download; }; then
    echo "csgbench: apt-get download libboost1.81-dev libfast-float-dev failed; the kigumi baseline is not built" >&2
    echo "apt-get download libboost1.81-dev libfast-float-dev failed" > "$OUT/why"
    exit 0
  fi
  for deb in "$OUT"/debs/*.deb; do dpkg-deb -x "$deb" "$OUT/deps"; done
  rm -rf "$OUT/debs"
fi
rm -f "$OUT/why"
touch "$OUT/ready"
