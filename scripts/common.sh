# Shared by the scripts in this folder: the Debian packages the project needs, and the build.
# Source it; it defines functions and changes nothing by itself.

RETARGET_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# Everything the build, the tests and the tool need, by Debian package name.
RETARGET_PACKAGES=(
  build-essential cmake ninja-build pkg-config
  libopencv-dev libceres-dev libspdlog-dev libfmt-dev libyaml-cpp-dev libcli11-dev catch2
  libavformat-dev libavcodec-dev libavutil-dev libswscale-dev libswresample-dev
  libavdevice-dev # capture devices (v4l2) as input, a v4l2loopback camera as output
  libdlib-dev libdlib-data nlohmann-json3-dev
  opencv-data # OpenCV's profile-face cascade: heads turned past dlib's frontal detector
  ffmpeg   # ffmpeg/ffprobe: test fixtures and the reference the tests compare against
  parallel # GNU parallel: the segment engine the tests drive (docs/segments.md)
)

# Installs the packages that are missing; quiet and quick when all are present.
ensure_packages() {
  local missing=() p
  for p in "${RETARGET_PACKAGES[@]}" "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "setup: installing ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -ne 0 ] && sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq >&2
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
}

# build DIR [cmake options...]: configures (once) and builds the project in DIR.
build_tree() {
  local dir="$1"; shift
  if [ ! -f "$dir/build.ninja" ]; then
    cmake -S "$RETARGET_ROOT" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  fi
  cmake --build "$dir" -j"$(nproc)"
}

# build_tools DIR: the build, and the benchmarks and fixture tools (build/tests/*_bench,
# bench_fixtures, make_example), which the tests' build leaves out.
build_tools() {
  build_tree "$1"
  cmake --build "$1" -j"$(nproc)" --target tools
}

# measure NAME COMMAND...: runs COMMAND, adding its wall seconds and peak RSS (KB) to the
# caller's associative arrays times[NAME] and rss[NAME] (declare -A them); its output goes to
# $work/out and $work/err ($work: the caller's scratch folder).
measure() {
  local name=$1; shift
  /usr/bin/time -f "%e %M" -o "$work/t" "$@" >"$work/out" 2>"$work/err"
  local t m
  read -r t m < "$work/t"
  times[$name]+="$t "; rss[$name]+="$m "
}

# median: the median of the numbers on standard input.
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
