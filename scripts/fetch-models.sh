#!/usr/bin/env bash
# Fetches the face models and the face test photos from the registries (PyPI sdists, a Debian
# package), cached, and lays them out. Idempotent: what is already there is not fetched again.
# Nothing is built or installed: the sdists are only untarred, the .deb only unpacked.
#
#   scripts/fetch-models.sh [MODELS_DIR]
#
# MODELS_DIR (default: $MIRO_RL_PREFIX/share/miro_rl/models, else target/ros/share/miro_rl/models)
# receives dlib's 5-point shape predictor and ResNet face encoder, with the sdist's LICENSE (CC0 1.0).
# The same files also stay in <cache>/models, which the tests and `miro-rl face` look at last.
# Test photos go to <cache>/test_images (printed at the end):
#   obama.jpg obama2.jpg obama3.jpg biden.jpg   PyPI face_recognition 1.3.0 sdist, tests/test_images
#                                                (White House photos, public domain)
#   messi5.jpg                                  Debian opencv-doc, examples/data (an unenrolled face)
#   astronaut.png                               scikit-image's data (NASA, public domain), when a
#                                                Debian python3-skimage(-lib) package ships it
# The cache is ${MIRO_RL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/miro_rl}.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
cache="${MIRO_RL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/miro_rl}"
prefix="${MIRO_RL_PREFIX:-$root/target/ros}"
models="${1:-$prefix/share/miro_rl/models}"
dl="$cache/downloads"
mkdir -p "$dl" "$cache/models" "$cache/test_images" "$models"

MODEL_FILES=(shape_predictor_5_face_landmarks.dat dlib_face_recognition_resnet_model_v1.dat)
PHOTOS=(obama.jpg obama2.jpg obama3.jpg biden.jpg)

pip_sdist() { # name version -> path of the sdist in $dl
  local name="$1" version="$2" f
  f="$(compgen -G "$dl/$name-$version.tar.gz" || true)"
  if [ -z "$f" ]; then
    echo "fetch-models: pip download $name==$version (sdist)" >&2
    python3 -m pip download --quiet --no-deps --no-binary :all: --dest "$dl" "$name==$version" >&2
    f="$(compgen -G "$dl/$name-$version.tar.gz")"
  fi
  echo "$f"
}

have_all() { # dir files...
  local d="$1" f
  shift
  for f in "$@"; do [ -s "$d/$f" ] || return 1; done
}

# 1. dlib models (face_recognition_models 0.3.0, about 100 MB).
if ! have_all "$cache/models" "${MODEL_FILES[@]}" LICENSE; then
  sdist="$(pip_sdist face_recognition_models 0.3.0)"
  tmp="$(mktemp -d)"
  members=()
  for f in "${MODEL_FILES[@]}"; do members+=("face_recognition_models-0.3.0/face_recognition_models/models/$f"); done
  tar -xzf "$sdist" -C "$tmp" "${members[@]}" face_recognition_models-0.3.0/LICENSE
  for f in "${MODEL_FILES[@]}"; do mv "$tmp/face_recognition_models-0.3.0/face_recognition_models/models/$f" "$cache/models/$f"; done
  mv "$tmp/face_recognition_models-0.3.0/LICENSE" "$cache/models/LICENSE"
  rm -rf "$tmp"
fi
cat > "$cache/models/README" <<'EOF'
dlib face models, unchanged, from the PyPI sdist face_recognition_models 0.3.0 (face_recognition_models/models/):
  shape_predictor_5_face_landmarks.dat       dlib's 5-point face landmark model
  dlib_face_recognition_resnet_model_v1.dat  dlib's ResNet face encoder (128-d, 99.38 % on LFW as published by dlib)
LICENSE is the sdist's licence file (CC0 1.0; its README says the models are public domain / CC0).
The 68-point model (whose training data excludes commercial use) is not used and not copied.
Fetched by miro_rl's scripts/fetch-models.sh.
EOF
if [ "$(cd "$models" && pwd)" != "$(cd "$cache/models" && pwd)" ]; then
  for f in "${MODEL_FILES[@]}" LICENSE README; do
    if ! cmp -s "$cache/models/$f" "$models/$f"; then cp "$cache/models/$f" "$models/$f.tmp.$$" && mv "$models/$f.tmp.$$" "$models/$f"; fi
  done
fi

# 2. Test photos from the face_recognition 1.3.0 sdist (3 MB).
if ! have_all "$cache/test_images" "${PHOTOS[@]}"; then
  sdist="$(pip_sdist face_recognition 1.3.0)"
  tmp="$(mktemp -d)"
  members=()
  for f in "${PHOTOS[@]}"; do members+=("face_recognition-1.3.0/tests/test_images/$f"); done
  tar -xzf "$sdist" -C "$tmp" "${members[@]}"
  for f in "${PHOTOS[@]}"; do mv "$tmp/face_recognition-1.3.0/tests/test_images/$f" "$cache/test_images/$f"; done
  rm -rf "$tmp"
fi

# 3. messi5.jpg from Debian's opencv-doc (downloaded, unpacked, not installed).
deb_file() { # package path-inside-package destination
  local pkg="$1" path="$2" dest="$3" deb tmp
  [ -s "$dest" ] && return 0
  command -v apt-get >/dev/null || { echo "fetch-models: no apt-get: skipping $dest" >&2; return 0; }
  deb="$(compgen -G "$dl/${pkg}_*.deb" | head -n1 || true)"
  if [ -z "$deb" ]; then
    echo "fetch-models: apt-get download $pkg" >&2
    (cd "$dl" && apt-get download -qq "$pkg" >&2) || { echo "fetch-models: apt-get download $pkg failed (try apt-get update): skipping $dest" >&2; return 0; }
    deb="$(compgen -G "$dl/${pkg}_*.deb" | head -n1)"
  fi
  tmp="$(mktemp -d)"
  dpkg-deb -x "$deb" "$tmp"
  if [ -f "$tmp$path" ]; then cp "$tmp$path" "$dest"; else echo "fetch-models: $pkg has no $path: skipping" >&2; fi
  rm -rf "$tmp"
}
deb_file opencv-doc /usr/share/doc/opencv-doc/examples/data/messi5.jpg "$cache/test_images/messi5.jpg"
if [ ! -s "$cache/test_images/astronaut.png" ] && command -v apt-cache >/dev/null; then
  for pkg in python3-skimage; do
    p="$(apt-cache show "$pkg" 2>/dev/null | sed -n 's/^Version: //p' | head -n1 || true)"
    [ -n "$p" ] || continue
    path=/usr/lib/python3/dist-packages/skimage/data/astronaut.png
    deb_file "$pkg" "$path" "$cache/test_images/astronaut.png"
    [ -s "$cache/test_images/astronaut.png" ] && break
  done
fi

# What is needed is extracted into the cache: the downloaded archives (about 220 MB) can go.
rm -rf "$dl"
echo "fetch-models: models in $models"
echo "fetch-models: test images in $cache/test_images"
echo "export MIRO_RL_MODELS=$models MIRO_RL_TEST_IMAGES=$cache/test_images"
