#!/usr/bin/env bash
# ensure-packages.sh WHO PKG...: installs the Debian packages of the list that
# are missing (apt-get, as root or through sudo); quick when all are there.
# WHO names the caller in the messages.  Used by setup.sh and
# cfd-coupler/setup-coupling.sh.
set -euo pipefail
who=${1:?usage: ensure-packages.sh WHO PKG...}; shift
missing=()
for p in "$@"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
[ ${#missing[@]} -gt 0 ] || exit 0
echo "$who: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" != 0 ]; then
  command -v sudo >/dev/null || { echo "$who: need root or sudo to install ${missing[*]}" >&2; exit 1; }
  SUDO=sudo
fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
