# Shared helpers of the ci/ scripts (sourced, not run).
#
# Nothing here installs behind the user's back: each helper installs one named thing only when
# it is missing, says so on one line first, and fails with a message that says what to do when
# it cannot (no root, no network).

# Root of the repository (the scripts cd there first).
ci_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

# The Python virtual environment for the ci/ tools. It lives under target/ so that a clean
# clone starts without one and `cargo clean` removes it; PEP 668 refuses system-wide pip.
ci_venv="${CI_VENV:-$ci_root/target/ci-venv}"

ci_say() { printf 'ci: %s\n' "$*" >&2; }

# ci_apt COMMAND PACKAGE: make COMMAND available, from Debian's PACKAGE when it is missing.
ci_apt() {
    command -v "$1" >/dev/null 2>&1 || ci_apt_install "$2"
}

# ci_apt_install PACKAGE: install a Debian package. apt-get needs root; with passwordless sudo
# it is used for that one call, otherwise the helper stops and names the package to install.
ci_apt_install() {
    local pkg="$1" sudo=()
    if [ "$(id -u)" -ne 0 ]; then
        if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
            sudo=(sudo -n)
        else
            ci_say "Debian's '$pkg' is needed and installing it needs root: run 'sudo apt-get install -y $pkg' and try again"
            return 1
        fi
    fi
    command -v apt-get >/dev/null 2>&1 || { ci_say "no apt-get here: install '$pkg' by hand"; return 1; }
    ci_say "installing Debian package '$pkg'"
    export DEBIAN_FRONTEND=noninteractive
    "${sudo[@]}" apt-get install -y -qq "$pkg" >/dev/null 2>&1 ||
        { "${sudo[@]}" apt-get update -qq >/dev/null && "${sudo[@]}" apt-get install -y -qq "$pkg" >/dev/null; }
}

# ci_rust_target TRIPLE: the rustup target, when it is not installed yet.
ci_rust_target() {
    rustup target list --installed | grep -qx "$1" && return 0
    ci_say "installing rust target $1 (rustup)"
    rustup target add "$1" >/dev/null
}

# ci_python PACKAGE…: print the venv's python after making sure it has the PyPI packages.
# A PACKAGE may carry a pin (`dask==2026.11.0`); it is imported by its name without the pin.
# CI_VENV chooses another environment (ci/dask-sweep uses target/dask-venv).
ci_python() {
    if [ ! -x "$ci_venv/bin/python" ]; then
        command -v python3 >/dev/null 2>&1 || ci_apt_install python3
        ci_say "creating the Python environment $ci_venv"
        python3 -m venv "$ci_venv" >&2 2>/dev/null || {
            # Debian's python3 needs python3-venv (ensurepip) to make one.
            rm -rf "$ci_venv"
            ci_apt_install python3-venv && python3 -m venv "$ci_venv" >&2
        }
    fi
    local pkg missing=()
    for pkg in "$@"; do
        local mod="${pkg%%[=<>]*}"
        "$ci_venv/bin/python" -c "import ${mod//-/_}" 2>/dev/null || missing+=("$pkg")
    done
    if [ "${#missing[@]}" -gt 0 ]; then
        ci_say "installing into it from PyPI: ${missing[*]}"
        "$ci_venv/bin/python" -m pip install --quiet --disable-pip-version-check "${missing[@]}" >&2
    fi
    printf '%s\n' "$ci_venv/bin/python"
}

# ci_sil_build: build the release `sil` binary (`cargo build --release -p sil`, in the host
# workspace's target directory: CARGO_TARGET_DIR, default target/) and export SIL, its absolute
# path, so that the scripts run after it use that binary instead of building it again.
ci_sil_build() {
    local dir="${CARGO_TARGET_DIR:-target}"
    [[ "$dir" = /* ]] || dir="$ci_root/$dir"
    (cd "$ci_root" && CARGO_TARGET_DIR="$dir" cargo build --release -p sil) || return 1
    export SIL="$dir/release/sil"
}
# ci_sil: make SIL name the release `sil`: the one the caller exported (ci/test.sh builds it
# once, in its own step), else built (or found current) by ci_sil_build, so that each script
# still works when run alone.
ci_sil() {
    if [[ -n "${SIL:-}" ]]; then
        [[ -x "$SIL" ]] || { ci_say "SIL=$SIL is no executable sil binary"; return 1; }
        return 0
    fi
    ci_sil_build
}

# ci_step NAME: start a timed step; the previous one's time is printed when the next starts.
ci_steps=()
ci_step_name=""
ci_step_start=0
ci_step() {
    ci_step_end
    ci_step_name="$*"
    ci_step_start=$(date +%s)
    printf '\n==> %s\n' "$ci_step_name"
}
ci_step_end() {
    [ -n "$ci_step_name" ] || return 0
    local took=$(($(date +%s) - ci_step_start))
    printf '<== %s: %d s\n' "$ci_step_name" "$took"
    ci_steps+=("$(printf '%5d s  %s' "$took" "$ci_step_name")")
    ci_step_name=""
}
# ci_summary: the time of every step, and the total.
ci_summary() {
    ci_step_end
    local line total=0
    printf '\n==> step times\n'
    for line in "${ci_steps[@]}"; do
        printf '%s\n' "$line"
        total=$((total + ${line%% s*}))
    done
    printf '%5d s  total\n' "$total"
}
