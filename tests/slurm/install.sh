#!/usr/bin/env bash
# Install Debian's Slurm (slurm-wlm: slurmctld, slurmd, the client commands,
# the basic plugins) and MUNGE if they are missing. Idempotent and quiet:
# when every package is already installed it prints nothing and touches
# nothing, so CI can call it on every run.
#
#   bash tests/slurm/install.sh
#
# Needs root (CI and the development machines run as root) and Debian's
# mirrors. No daemon is started here: tests/slurm/start.sh starts private
# ones and records their pids, so tests/slurm/stop.sh can stop exactly those.
set -euo pipefail

# slurm-wlm is the metapackage (slurmctld, slurmd, slurm-client,
# slurm-wlm-basic-plugins). Recommends are skipped: they add ~35 plugin
# packages (HDF5, InfluxDB, ROCm, IPMI profiling ...) that a one-node test
# cluster never loads. procps gives ps, used by stop.sh to check pids.
PACKAGES=(slurm-wlm munge procps)

installed() {
    [[ "$(dpkg-query -W -f='${db:Status-Status}' "$1" 2>/dev/null)" == installed ]]
}

missing=()
for p in "${PACKAGES[@]}"; do
    installed "$p" || missing+=("$p")
done
[[ ${#missing[@]} -eq 0 ]] && exit 0

if [[ $(id -u) -ne 0 ]]; then
    echo "install.sh: need root to install: ${missing[*]}" >&2
    exit 1
fi

# Maintainer scripts chatter on stderr (debconf, useradd, invoke-rc.d being
# denied); keep it in a log and show it only if apt fails.
log=$(mktemp)
trap 'rm -f "$log"; [[ -n ${made_policy:-} ]] && rm -f "$policy"; true' EXIT

# Package scripts would start munge/slurmd/slurmctld through invoke-rc.d on
# a machine without systemd, leaving daemons nobody recorded (and a
# system-wide munged holding /run/munge). Docker-style images ship a
# policy-rc.d that forbids that; where none exists, put one in place for the
# duration of the install and remove it afterwards.
policy=/usr/sbin/policy-rc.d
if [[ ! -e $policy ]]; then
    printf '#!/bin/sh\nexit 101\n' >"$policy"
    chmod 755 "$policy"
    made_policy=1
fi

echo "install.sh: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
apt_opts=(-qq -o Dpkg::Use-Pty=0 -o APT::Install-Recommends=false)
# The package lists may be absent (fresh image) or stale; refresh once.
if ! { apt-get "${apt_opts[@]}" update &&
       apt-get "${apt_opts[@]}" install -y "${missing[@]}"; } >"$log" 2>&1; then
    cat "$log" >&2
    echo "install.sh: apt-get failed" >&2
    exit 1
fi

for p in "${PACKAGES[@]}"; do
    installed "$p" || { echo "install.sh: $p did not install" >&2; exit 1; }
done
