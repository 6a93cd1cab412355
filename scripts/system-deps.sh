#!/usr/bin/env bash
# Make sure the system libraries cse1 needs are present (fast when they are).
#   libosmesa6: OSMesa, MuJoCo's offscreen software renderer (no display, no GPU).
# As root: installs them with apt-get. Otherwise: prints the exact command and fails.
# For tests: CSE1_ASSUME_MISSING="pkg ..." pretends those are missing, CSE1_ASSUME_NONROOT=1
# pretends not to be root (nothing is installed then).
set -euo pipefail

missing=()
if [ -n "${CSE1_ASSUME_MISSING:-}" ]; then
  read -r -a missing <<< "$CSE1_ASSUME_MISSING"
elif ! grep -q 'libOSMesa\.so' <<< "$(ldconfig -p 2>/dev/null || true)"; then
  # (not "ldconfig -p | grep -q": with pipefail, grep's early exit can kill ldconfig with
  # SIGPIPE, and the failed pipeline read as "missing" on a busy machine)
  missing+=(libosmesa6)
fi
if [ ${#missing[@]} -eq 0 ]; then
  exit 0
fi

if ! command -v apt-get >/dev/null 2>&1; then
  echo "cse1: missing system libraries: ${missing[*]} (OSMesa for offscreen rendering)." >&2
  echo "cse1: this is not a Debian/Ubuntu system; install OSMesa with your package manager" >&2
  echo "cse1: (e.g. 'dnf install mesa-libOSMesa' or 'brew install mesa'), then re-run make." >&2
  exit 1
fi

if [ "$(id -u)" -ne 0 ] || [ -n "${CSE1_ASSUME_NONROOT:-}" ]; then
  echo "cse1: missing system libraries: ${missing[*]} (OSMesa for offscreen rendering)." >&2
  echo "cse1: install them with:" >&2
  echo "" >&2
  echo "    sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
  echo "" >&2
  echo "cse1: then re-run the make command." >&2
  exit 1
fi

echo "cse1: installing system libraries: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
ldconfig
echo "cse1: system libraries installed"
