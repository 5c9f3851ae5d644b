#!/usr/bin/env bash
# Builds the Fast DDS interop peer (tests/peers/fastdds/fastdds_peer.cpp) into OUT_DIR.
#
#   build.sh OUT_DIR keyed     -> OUT_DIR/keyed/fastdds_peer    types from idl/ as they are
#   build.sh OUT_DIR keyless   -> OUT_DIR/keyless/fastdds_peer  types from a copy of idl/
#                                 with every @key removed (what ROS 2 Humble's rosidl
#                                 registers: it ignores @key)
#
# The types are generated at build time by `fastddsgen -cs -typeros2` (Debian package
# fastddsgen) and compiled against Debian's libfastrtps-dev (Fast DDS 2.9); nothing
# generated is committed. The build is cached: it is redone only when the IDL, the peer's
# source or this script changed (a hash of them is kept in OUT_DIR/FLAVOUR/inputs.sha256).
# Prints the path of the binary on its last line.
set -euo pipefail
out_root=${1:?usage: build.sh OUT_DIR keyed|keyless}
flavour=${2:?usage: build.sh OUT_DIR keyed|keyless}
case "$flavour" in keyed|keyless) ;; *) echo "build.sh: flavour must be keyed or keyless, not '$flavour'" >&2; exit 2 ;; esac
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../../.." && pwd)
mkdir -p "$out_root/$flavour"
out=$(cd "$out_root/$flavour" && pwd)
for tool in fastddsgen g++; do
  command -v "$tool" >/dev/null || { echo "build.sh: $tool not found (apt-get install fastddsgen libfastrtps-dev g++)" >&2; exit 3; }
done
[ -f /usr/include/fastdds/dds/domain/DomainParticipant.hpp ] || { echo "build.sh: Fast DDS headers not found (apt-get install libfastrtps-dev)" >&2; exit 3; }

hash=$( (cd "$repo" && cat idl/aerofed_msgs/msg/*.idl tests/peers/fastdds/fastdds_peer.cpp tests/peers/fastdds/build.sh; echo "$flavour") | sha256sum | cut -d' ' -f1)
if [ -x "$out/fastdds_peer" ] && [ "$(cat "$out/inputs.sha256" 2>/dev/null)" = "$hash" ]; then
  echo "$out/fastdds_peer"
  exit 0
fi
rm -rf "$out/idl" "$out/gen" "$out/fastdds_peer" "$out/inputs.sha256"
mkdir -p "$out/idl/aerofed_msgs/msg" "$out/gen"
if [ "$flavour" = keyless ]; then
  # Humble's rosidl drops @key: the same structs, no key members.
  for f in "$repo"/idl/aerofed_msgs/msg/*.idl; do
    sed -e 's/@key[[:space:]]\+//g' "$f" > "$out/idl/aerofed_msgs/msg/$(basename "$f")"
  done
  if grep -q '@key' "$out"/idl/aerofed_msgs/msg/*.idl; then
    echo "build.sh: @key left in the keyless IDL copy" >&2; exit 4
  fi
else
  cp "$repo"/idl/aerofed_msgs/msg/*.idl "$out/idl/aerofed_msgs/msg/"
fi
(cd "$out/idl" && fastddsgen -cs -typeros2 -replace -I . -d "$out/gen" aerofed_msgs/msg/*.idl) > "$out/fastddsgen.log" 2>&1 \
  || { cat "$out/fastddsgen.log" >&2; echo "build.sh: fastddsgen failed" >&2; exit 5; }
# Two compile jobs at a time (the machines have 2 cores).
objs=()
for src in "$out"/gen/*.cxx "$here/fastdds_peer.cpp"; do
  objs+=("$out/gen/$(basename "${src%.*}").o")
done
printf '%s\n' "$out"/gen/*.cxx "$here/fastdds_peer.cpp" \
  | xargs -P 2 -I{} sh -c 'src="$1"; obj="$2/gen/$(basename "${src%.*}").o"; g++ -std=c++17 -O1 -w -I "$2/gen" -c "$src" -o "$obj"' _ {} "$out"
g++ -o "$out/fastdds_peer.tmp" "${objs[@]}" -lfastrtps -lfastcdr -lpthread
mv "$out/fastdds_peer.tmp" "$out/fastdds_peer"
echo "$hash" > "$out/inputs.sha256"
echo "$out/fastdds_peer"
