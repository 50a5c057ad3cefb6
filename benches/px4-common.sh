# Set-up shared by the PX4 SITL benchmarks (sourced, not run): checks the PX4 build, builds
# rflysat unless BIN is given, and makes a temporary directory removed on exit.
#
# Environment: BIN (default target/release/rflysat, built here unless given), PX4 (default
# ../shared/px4-sitl). Sets: px4, BIN, tmp. Call from the repository root.
px4=${PX4:-../shared/px4-sitl}
if [ ! -x "$px4/bin/px4" ]; then
  echo "no PX4 SITL build at $px4 (set PX4=DIR)" >&2
  exit 1
fi
if [ -z "${BIN:-}" ]; then
  nice cargo build --release --quiet
  BIN=target/release/rflysat
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
