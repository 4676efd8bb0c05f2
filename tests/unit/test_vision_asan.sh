#!/bin/sh
# Builds the vision and triangulation tests with AddressSanitizer and UndefinedBehaviorSanitizer
# into a directory under /tmp (no make, nothing in build/) and runs them. The tests named
# *BadInput* feed the bad input (empty and saturated windows, blobs at the image border, merging
# blobs, windows outside the image, bad frames, indices and times); by default every test runs.
#
#   tests/unit/test_vision_asan.sh                      # all vision tests
#   GTEST_FILTER='*BadInput*' tests/unit/test_vision_asan.sh
#   CXX=clang++ OUT=/tmp/vgfc-asan-clang tests/unit/test_vision_asan.sh
set -eu
cd "$(dirname "$0")/../.."
CXX=${CXX:-g++}
OUT=${OUT:-/tmp/vgfc-vision-asan}
FILTER=${GTEST_FILTER:-*}
FLAGS="-std=c++20 -O1 -g -fno-omit-frame-pointer -fsanitize=address,undefined -fno-sanitize-recover=all \
  -DVGFC_TEST_BUILD -DEIGEN_RUNTIME_NO_MALLOC -Isrc -I. -Itests -isystem /usr/include/eigen3 \
  -isystem /usr/include/opencv4"
LIBS="-lopencv_calib3d -lopencv_imgproc -lopencv_core -lgtest -lgtest_main -lpthread"
mkdir -p "$OUT/obj"

objs=""
for src in src/vision/*.cpp src/camera/*.cpp src/math/*.cpp src/base/heap_guard.cpp; do
  obj="$OUT/obj/$(echo "$src" | tr / _).o"
  if [ ! -f "$obj" ] || [ "$src" -nt "$obj" ] || [ -n "$(find src -name '*.hpp' -newer "$obj" | head -n 1)" ]; then
    echo "  CXX-ASAN $src"
    $CXX $FLAGS -c "$src" -o "$obj"
  fi
  objs="$objs $obj"
done

failed=0
for test in tests/unit/test_vision_*.cpp tests/unit/test_triangulation.cpp; do
  name=$(basename "$test" .cpp)
  echo "  LINK-ASAN $name"
  $CXX $FLAGS "$test" $objs -o "$OUT/$name" $LIBS
  if ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1 \
       "$OUT/$name" --gtest_filter="$FILTER" --gtest_brief=1 >"$OUT/$name.log" 2>&1; then
    echo "  PASS     $name: $(grep -h '^\[  PASSED  \]\|^\[  SKIPPED \]' "$OUT/$name.log" | tr -s ' ' | tr '\n' ' ')"
  else
    echo "  FAIL     $name: see $OUT/$name.log"
    failed=1
  fi
done
exit $failed
