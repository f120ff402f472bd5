#!/usr/bin/env bash
# run_solver_checks.sh - checks of the triboGasFoam solver
#
#  * cavity-eps1 (voidfraction = 1, no particle source): triboGasFoam must
#    reproduce Debian's icoFoam (viscousStress laplacian; models A and B) and
#    Debian's pimpleFoam in PISO mode (viscousStress full), and a restart
#    from a written time must continue the run unchanged;
#  * channel-drag (uniform voidfraction 0.5, drag + explicit force): plug
#    flow with the analytic linear pressure, models A and B, with and
#    without Us/Fexp;
#  * channel-eps-ramp (voidfraction 0.8 -> 0.4): constant superficial flux and
#    the pressure drop of model A (Bernoulli, dp = (Uout^2 - Uin^2)/2) and of
#    model B (momentum balance, dp = eps U (Uout - Uin)), which differ;
#  * channel-ddt-eps (voidfraction decreasing in time, read from the time
#    directories): the d(eps)/dt term pushes the gas out, phi = -deps/dt A x;
#    with ddtVoidfraction off there is no flow;
#  * periodic-meanflux (a periodic channel driven by meanFlux from rest): a restart
#    continues from the driving gradient reached (uniform/meanFluxProperties);
#  * an invalid modelType is rejected;
#
# and of the compressible triboRhoGasFoam:
#
#  * rho-shocktube (Sod, voidfraction = 1, no particle source): the same
#    fields as Debian's rhoPimpleFoam (model A and B), and a restart;
#  * rho-shocktube at 100 and 200 cells: L1 errors of rho, u, p against the
#    exact Riemann solution, bounded and decreasing with resolution;
#  * rho-shocktube with uniform voidfraction 0.5, model A: U, p, T, rho as
#    with voidfraction 1, the superficial mass flux phi halved;
#  * rho-nozzle, the paper's pulse (inlet total pressure 1 -> 1.5 bar):
#    exit speed and mass flow against the isentropic expansion 1.5 -> 1 bar
#    (256 m/s, M 0.78), the jet above 200 m/s; with voidfraction 0.5
#    (model A) the same fields and half the mass flow;
#  * rho-channel-drag (uniform voidfraction 0.5, drag + explicit force):
#    plug flow with the linear pressure of the momentum balance, A and B;
#  * rho-drag-decay (gas through fixed particles, periodic): the velocity
#    decays as exp(-t/tau) (implicit Euler to 1e-8), the temperature stays,
#    models A and B;
#  * ddtVoidfraction off and coupler on with adjustTimeStep are rejected.
#
# Runs setup-openfoam.sh first (quick when everything is built).  Cases run
# in a temporary directory (kept if KEEP_WORK=1).  Last line of output:
# 'N passed, N failed'; exit status non-zero if any check failed.

set -uo pipefail

HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
CFD="$(cd "$HERE/.." && pwd)"
CASES="$CFD/cases"
PY="${PYTHON:-python3}"
export PYTHONDONTWRITEBYTECODE=1
CHECK="$PY $HERE/check_results.py"

PASS=0
FAIL=0

summary_and_exit() {
    echo "$PASS passed, $FAIL failed"
    [ "$FAIL" = 0 ]
    exit $?
}

if ! "$CFD/setup-openfoam.sh"; then
    echo "FAIL setup: setup-openfoam.sh failed"
    FAIL=$((FAIL + 1))
    summary_and_exit
fi
# shellcheck source=../openfoam-env.sh
if ! . "$CFD/openfoam-env.sh"; then
    echo "FAIL setup: openfoam-env.sh failed"
    FAIL=$((FAIL + 1))
    summary_and_exit
fi

WORK="$(mktemp -d "${TMPDIR:-/tmp}/tribo-solver-checks.XXXXXX")"
if [ "${KEEP_WORK:-0}" = 1 ]; then
    echo "work dir: $WORK (kept)"
else
    trap 'rm -rf "$WORK"' EXIT
fi

# check NAME COMMAND... : run COMMAND, count and report its result
check() {
    local name="$1" out
    shift
    if out="$("$@" 2>&1)"; then
        PASS=$((PASS + 1))
        echo "PASS $name: $out"
    else
        FAIL=$((FAIL + 1))
        echo "FAIL $name: $out"
    fi
}

# prep CASE RUNDIR : copy a case and mesh it
prep() {
    rm -rf "$WORK/$2"
    cp -r "$CASES/$1" "$WORK/$2"
    (cd "$WORK/$2" && blockMesh > log.blockMesh 2>&1) \
        || { echo "blockMesh failed in $2"; tail -n 5 "$WORK/$2/log.blockMesh"; return 1; }
}

# solve RUNDIR APP : run APP in RUNDIR (log in RUNDIR/log.APP)
solve() {
    (cd "$WORK/$1" && "$2" > "log.$2" 2>&1) \
        || { echo "$2 failed in $1:"; tail -n 8 "$WORK/$1/log.$2"; return 1; }
}

# setkey RUNDIR FILE KEY VALUE : replace 'KEY ...;' in RUNDIR/FILE
setkey() {
    sed -i -E "s/^([[:space:]]*$3)[[:space:]]+[^;]*;/\1 $4;/" "$WORK/$1/$2"
    grep -Eq "^[[:space:]]*$3 $4;" "$WORK/$1/$2" || { echo "cannot set $3 in $1/$2"; return 1; }
}

# run_tgf RUNDIR [KEY VALUE]... : set couplingProperties entries, run triboGasFoam
run_tgf() {
    local dir="$1"
    shift
    while [ $# -ge 2 ]; do
        setkey "$dir" constant/couplingProperties "$1" "$2" || return 1
        shift 2
    done
    solve "$dir" triboGasFoam
}

echo "== cavity-eps1: voidfraction = 1, no source"
t_cav_A() {
    run_tgf cav_A modelType A viscousStress laplacian \
        && $CHECK compare "$WORK/cav_ico" "$WORK/cav_A"
}
t_cav_B() {
    run_tgf cav_B modelType B viscousStress laplacian \
        && $CHECK compare "$WORK/cav_ico" "$WORK/cav_B"
}
t_cav_full() {
    solve cav_pimple pimpleFoam \
        && run_tgf cav_full modelType A viscousStress full \
        && $CHECK compare "$WORK/cav_pimple" "$WORK/cav_full"
}
t_cav_restart() {  # stop at 0.05, continue from latestTime to 0.1
    setkey cav_restart system/controlDict endTime 0.05 \
        && run_tgf cav_restart modelType A viscousStress laplacian \
        && setkey cav_restart system/controlDict endTime 0.1 \
        && setkey cav_restart system/controlDict startFrom latestTime \
        && solve cav_restart triboGasFoam \
        && $CHECK compare "$WORK/cav_A" "$WORK/cav_restart"
}
if prep cavity-eps1 cav_ico && solve cav_ico icoFoam; then
    check "icoFoam runs on cavity-eps1" true
    prep cavity-eps1 cav_A && check "cavity model A (laplacian) == icoFoam" t_cav_A
    prep cavity-eps1 cav_B && check "cavity model B (laplacian) == icoFoam" t_cav_B
    prep cavity-eps1 cav_pimple && prep cavity-eps1 cav_full \
        && check "cavity model A (full stress) == pimpleFoam (PISO mode)" t_cav_full
    echo "info: full viscous stress vs icoFoam (differs by the transpose term):" \
        "$($CHECK compare "$WORK/cav_ico" "$WORK/cav_full" --tol 1 2>&1)"
    prep cavity-eps1 cav_restart \
        && check "cavity restart from t=0.05 == uninterrupted run" t_cav_restart
else
    check "icoFoam runs on cavity-eps1" false
fi

# prep_cc CASE RUNDIR : prep + cell centres in RUNDIR/0/C
prep_cc() {
    prep "$1" "$2" \
        && (cd "$WORK/$2" && postProcess -func writeCellCentres -time 0 > log.cellCentres 2>&1) \
        || { echo "writeCellCentres failed in $2"; return 1; }
}

echo "== channel-drag: voidfraction 0.5, Ksl 12 kg/(m3 s), rho 1.2, U = 1 m/s"
# -dp/dx = (Ksl (U - Us) - Fexp)/(rho eps), for model A and model B alike
t_drag() {  # RUNDIR MODEL G
    run_tgf "$1" modelType "$2" && $CHECK drag "$WORK/$1" --G "$3"
}
for m in A B; do
    if prep_cc channel-drag drag_$m; then
        check "channel-drag model $m, Us = 0.25, Fexp = 2.4: G = 11" t_drag drag_$m $m 11
    else
        check "channel-drag model $m setup" false
    fi
    if prep_cc channel-drag drag0_$m && rm -f "$WORK/drag0_$m/0/Us" "$WORK/drag0_$m/0/Fexp"; then
        check "channel-drag model $m, no Us/Fexp files: G = 20" t_drag drag0_$m $m 20
    else
        check "channel-drag model $m (no Us/Fexp) setup" false
    fi
done

echo "== channel-eps-ramp: voidfraction 0.8 -> 0.4, no drag, U in = 1 m/s"
t_ramp() {  # RUNDIR MODEL DP
    run_tgf "$1" modelType "$2" && $CHECK ramp "$WORK/$1" --dp "$3"
}
for m in A B; do
    case $m in
        A) dp=1.5 ;;   # (Uout^2 - Uin^2)/2 = (4 - 1)/2
        B) dp=0.8 ;;   # eps U (Uout - Uin) = 0.8*1*(2 - 1)
    esac
    if prep_cc channel-eps-ramp ramp_$m; then
        check "channel-eps-ramp model $m: dp = $dp" t_ramp ramp_$m $m $dp
    else
        check "channel-eps-ramp model $m setup" false
    fi
done

echo "== channel-ddt-eps: closed channel, voidfraction(t) = 0.8 - 0.5 t read from time dirs"
t_ddt() {  # RUNDIR ddtVoidfraction RATE
    (cd "$WORK/$1" && "$PY" "$CASES/channel-ddt-eps/prescribeVoidfraction.py" . > /dev/null) \
        && run_tgf "$1" ddtVoidfraction "$2" \
        && $CHECK ddt "$WORK/$1" --rate "$3" --area 0.01
}
if prep_cc channel-ddt-eps ddt_on && prep_cc channel-ddt-eps ddt_off; then
    check "channel-ddt-eps, ddtVoidfraction on: phi = 0.5 A x" t_ddt ddt_on on 0.5
    check "channel-ddt-eps, ddtVoidfraction off: phi = 0" t_ddt ddt_off off 0
else
    check "channel-ddt-eps setup" false
fi

echo "== periodic-meanflux: start-up of a driven periodic channel, meanFlux"
t_mf_restart() {  # stop at 0.1, continue from latestTime to 0.2: the gradient reached is read back
    solve mf_full triboGasFoam \
        && setkey mf_restart system/controlDict endTime 0.1 \
        && solve mf_restart triboGasFoam \
        && [ -f "$WORK/mf_restart/0.1/uniform/meanFluxProperties" ] \
        && cp -r "$WORK/mf_restart" "$WORK/mf_nostate" \
        && rm "$WORK/mf_nostate/0.1/uniform/meanFluxProperties" \
        && for d in mf_restart mf_nostate; do
               setkey $d system/controlDict endTime 0.2 && setkey $d system/controlDict startFrom latestTime \
                   && solve $d triboGasFoam || return 1
           done \
        && grep -q "read from uniform/meanFluxProperties" "$WORK/mf_restart/log.triboGasFoam" \
        && $CHECK compare "$WORK/mf_full" "$WORK/mf_restart"
}
if prep periodic-meanflux mf_full && prep periodic-meanflux mf_restart; then
    check "meanFlux restart from t=0.1 == uninterrupted run" t_mf_restart
    echo "info: a restart from the dictionary's gradient instead (the file removed):" \
        "$($CHECK compare "$WORK/mf_full" "$WORK/mf_nostate" --tol 1 2>&1)"
else
    check "periodic-meanflux setup" false
fi

echo "== input errors"
t_bad_model() {
    setkey bad_model constant/couplingProperties modelType C || return 1
    if (cd "$WORK/bad_model" && triboGasFoam > log.triboGasFoam 2>&1); then
        echo "triboGasFoam accepted modelType C"
        return 1
    fi
    grep -q "Unknown modelType" "$WORK/bad_model/log.triboGasFoam" \
        && echo "rejected with 'Unknown modelType C'"
}
prep cavity-eps1 bad_model && check "modelType C is rejected" t_bad_model

# ------------------------------------------------------------ triboRhoGasFoam

# run_trgf RUNDIR [KEY VALUE]... : set couplingProperties entries, run triboRhoGasFoam
run_trgf() {
    local dir="$1"
    shift
    while [ $# -ge 2 ]; do
        setkey "$dir" constant/couplingProperties "$1" "$2" || return 1
        shift 2
    done
    solve "$dir" triboRhoGasFoam
}

# prep_sod RUNDIR NX : shock tube with NX cells, Sod's states, cell centres
prep_sod() {
    prep rho-shocktube "$1" \
        && setkey "$1" system/blockMeshDict nx "$2" \
        && (cd "$WORK/$1" && blockMesh > log.blockMesh 2>&1 && setFields > log.setFields 2>&1 \
            && postProcess -func writeCellCentres -time 0 > log.cellCentres 2>&1) \
        || { echo "shock tube setup failed in $1"; return 1; }
}

# set_eps RUNDIR VALUE : uniform voidfraction
set_eps() {
    sed -i -E "s/^internalField[[:space:]]+uniform[[:space:]]+[^;]*;/internalField   uniform $2;/" \
        "$WORK/$1/0/voidfraction"
    grep -q "^internalField   uniform $2;" "$WORK/$1/0/voidfraction" \
        || { echo "cannot set voidfraction in $1"; return 1; }
}

SOD_FIELDS="U p T rho phi"
echo "== rho-shocktube: Sod's problem, voidfraction = 1, no source"
t_sod_A() {
    run_trgf sod_A modelType A && $CHECK compare "$WORK/sod_ref" "$WORK/sod_A" --fields $SOD_FIELDS
}
t_sod_B() {
    run_trgf sod_B modelType B && $CHECK compare "$WORK/sod_ref" "$WORK/sod_B" --fields $SOD_FIELDS
}
t_sod_restart() {  # stop at 0.0035, continue from latestTime to 0.007
    setkey sod_restart system/controlDict endTime 0.0035 \
        && run_trgf sod_restart modelType A \
        && setkey sod_restart system/controlDict endTime 0.007 \
        && setkey sod_restart system/controlDict startFrom latestTime \
        && solve sod_restart triboRhoGasFoam \
        && $CHECK compare "$WORK/sod_A" "$WORK/sod_restart" --fields $SOD_FIELDS --tol 1e-12
}
t_sod_exact() {
    prep_sod sod_200 200 && run_trgf sod_200 modelType A \
        && $CHECK sod "$WORK/sod_A" "$WORK/sod_200" --cp 1005 --max-l1 0.02 0.04 0.02 --conv 0.8
}
t_sod_eps() {  # model A, uniform eps: eps cancels, phi = eps rho U
    set_eps sod_eps 0.5 && run_trgf sod_eps modelType A \
        && $CHECK compare "$WORK/sod_A" "$WORK/sod_eps" --fields $SOD_FIELDS \
               --scale phi=0.5 --tol 1e-9
}
if prep_sod sod_ref 100 && solve sod_ref rhoPimpleFoam; then
    check "rhoPimpleFoam runs on rho-shocktube" true
    prep_sod sod_A 100 && check "shock tube model A == rhoPimpleFoam" t_sod_A
    prep_sod sod_B 100 && check "shock tube model B == rhoPimpleFoam" t_sod_B
    prep_sod sod_restart 100 && check "shock tube restart from t=0.0035 == uninterrupted run" t_sod_restart
    check "shock tube vs exact Riemann solution, 100 and 200 cells" t_sod_exact
    prep_sod sod_eps 100 && check "shock tube, voidfraction 0.5 (model A) == voidfraction 1, phi x 0.5" t_sod_eps
else
    check "rhoPimpleFoam runs on rho-shocktube" false
fi

echo "== rho-nozzle: inlet total pressure 1 -> 1.5 bar (the paper's pulse), exit at 1 bar"
NOZZLE_ARGS="--cp 1005 --p0 1.5e5 --T0 298.15 --pe 1e5 --area 1e-6 --min-speed 200"
t_nozzle() {  # RUNDIR EPS
    run_trgf "$1" modelType A && $CHECK nozzle "$WORK/$1" $NOZZLE_ARGS --eps "$2"
}
t_nozzle_ref() {  # h, momentum predictor, viscous, non-orthogonal mesh
    solve noz_ref rhoPimpleFoam \
        && $CHECK compare "$WORK/noz_ref" "$WORK/noz_1" --fields U p T rho phi
}
t_nozzle_restart() {  # stop at 0.25 ms, continue to 0.5 ms
    setkey noz_restart system/controlDict endTime 0.00025 \
        && run_trgf noz_restart modelType A \
        && setkey noz_restart system/controlDict endTime 0.0005 \
        && setkey noz_restart system/controlDict startFrom latestTime \
        && solve noz_restart triboRhoGasFoam \
        && $CHECK compare "$WORK/noz_1" "$WORK/noz_restart" --fields U p T rho phi --tol 1e-12
}
if prep rho-nozzle noz_1; then
    check "nozzle jet: exit speed and mass flow vs isentropic (voidfraction 1)" t_nozzle noz_1 1
    prep rho-nozzle noz_ref && check "nozzle model A == rhoPimpleFoam" t_nozzle_ref
    prep rho-nozzle noz_restart && check "nozzle restart from t=0.25 ms == uninterrupted run" t_nozzle_restart
else
    check "rho-nozzle setup" false
fi
t_nozzle_eps() {  # model A, uniform eps 0.5: the fields of eps 1, phi halved
    t_nozzle noz_05 0.5 \
        && $CHECK compare "$WORK/noz_1" "$WORK/noz_05" --fields U p T rho phi \
               --scale phi=0.5 --tol 1e-9
}
if prep rho-nozzle noz_05 && set_eps noz_05 0.5; then
    check "nozzle jet, voidfraction 0.5 (model A): same fields, half the mass flow" t_nozzle_eps
else
    check "rho-nozzle voidfraction 0.5 setup" false
fi

echo "== rho-channel-drag: air, voidfraction 0.5, Ksl 12 kg/(m3 s), U = 1 m/s, outlet 1 bar"
# -dp/dx = (Ksl (U - Us) - Fexp)/eps = 13.2 Pa/m for model A and model B alike
# (the gas expands by dp/p ~ 1e-4 along the bed: U and p within 5e-4)
t_rdrag() {  # RUNDIR MODEL
    run_trgf "$1" modelType "$2" && $CHECK drag "$WORK/$1" --G 13.2 --pout 1e5 --tol 5e-4
}
for m in A B; do
    if prep_cc rho-channel-drag rdrag_$m; then
        check "rho-channel-drag model $m, Us = 0.25, Fexp = 2.4: G = 13.2 Pa/m" t_rdrag rdrag_$m $m
    else
        check "rho-channel-drag model $m setup" false
    fi
done

echo "== rho-drag-decay: air at 10 m/s through fixed particles (voidfraction 0.5, Ksl 12), periodic box"
# U = U0 exp(-t/tau), tau = eps rho/Ksl (A), eps^2 rho/Ksl (B); T unchanged
t_decay() {  # RUNDIR MODEL
    run_trgf "$1" modelType "$2" \
        && $CHECK decay "$WORK/$1" --Ksl 12 --eps 0.5 --model "$2" --U0 10 --T0 298.15 --dt 1e-4
}
for m in A B; do
    if prep rho-drag-decay decay_$m; then
        check "rho-drag-decay model $m: U0 exp(-t/tau), T constant" t_decay decay_$m $m
    else
        check "rho-drag-decay model $m setup" false
    fi
done

echo "== triboRhoGasFoam input errors"
# reject RUNDIR MESSAGE : triboRhoGasFoam must fail (within 60 s) and say MESSAGE
reject() {
    if (cd "$WORK/$1" && timeout 60 triboRhoGasFoam > log.triboRhoGasFoam 2>&1); then
        echo "triboRhoGasFoam accepted the input of $1"
        return 1
    fi
    grep -q "$2" "$WORK/$1/log.triboRhoGasFoam" && echo "rejected with '$2'"
}
t_rho_ddt_off() {
    setkey rbad_ddt constant/couplingProperties ddtVoidfraction off \
        && reject rbad_ddt "ddtVoidfraction off is not supported"
}
t_rho_coupler_adjust() {  # refused before any connection is tried
    echo "coupler on;" >> "$WORK/rbad_cpl/constant/couplingProperties" \
        && setkey rbad_cpl system/controlDict adjustTimeStep yes \
        && reject rbad_cpl "coupler on and adjustTimeStep yes"
}
prep rho-shocktube rbad_ddt && check "triboRhoGasFoam rejects ddtVoidfraction off" t_rho_ddt_off
prep rho-shocktube rbad_cpl && check "triboRhoGasFoam rejects coupler on with adjustTimeStep yes" t_rho_coupler_adjust

summary_and_exit
