"""One wire format (cfd-coupler/wire/wire.toml): the daemon reads it, the C++ clients take
tribo_wire.h generated from it; this fails when the three disagree."""
import subprocess
import sys

from harness import PY, ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import wire  # noqa: E402

WIRE = ROOT / "cfd-coupler" / "wire"


def test_header_is_generated_from_the_definition():
    r = subprocess.run([PY, str(WIRE / "gen_header.py"), "--check"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr


def test_cpp_clients_see_the_layout_the_daemon_reads(tmp_path):
    """A C++ program compiled against the clients' headers prints the layout; it must be the
    daemon's, column by column."""
    prog = tmp_path / "layout.cpp"
    tables = list(wire.SPEC["tables"])
    groups = list(wire.SPEC["fields"])
    lines = ['#include "triboCouplerClient.H"', "#include <cstdio>", "int main() {",
             'printf("protocol %d %s\\n", tribocoupler::kProtocol, tribowire::kUnits);']
    for t in tables:
        lines.append(f'printf("{t} %d\\n", tribowire::{t}::ncol);')
        for c in wire.columns(t):
            lines.append(f'printf("{t}.{c} %d\\n", (int)tribowire::{t}::{c});')
    for g in groups:
        for n, _ in wire.frames(g):
            lines.append(f'printf("{g}.{n} %d %d\\n", (int)tribowire::{g}::{n}, '
                         f'tribowire::{g}::ncomp[tribowire::{g}::{n}]);')
    lines.append("return 0; }")
    prog.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "layout"
    subprocess.run(["g++", "-std=c++11", f"-I{WIRE}", str(prog), "-o", str(exe), "-ldl"], check=True, timeout=120)
    out = dict(l.split(" ", 1) for l in subprocess.run([str(exe)], capture_output=True, text=True,
                                                        check=True).stdout.splitlines())
    assert out["protocol"] == f"{wire.PROTOCOL} {wire.UNITS}"
    for t in tables:
        assert int(out[t]) == wire.ncol(t)
        for k, c in enumerate(wire.columns(t)):
            assert int(out[f"{t}.{c}"]) == k
    for g in groups:
        for k, (n, comp) in enumerate(wire.frames(g)):
            assert out[f"{g}.{n}"] == f"{k} {comp}"


def test_header_writer_and_keys(tmp_path):
    """tribocoupler::Header (the one writer of the JSON header frames on the C++ side) writes what
    a JSON reader reads back, escapes included, and tribowire::key has every header key of
    wire.toml spelt as there."""
    sys.path.insert(0, str(WIRE))
    import json

    import gen_header
    keys = gen_header.header_keys(wire.SPEC)
    assert {"type", "exchange", "rank", "m", "senders", "n_lost", "t_compute"} <= set(keys)
    prog = tmp_path / "hdr.cpp"
    lines = ['#include "triboCouplerClient.H"', "#include <cstdio>", "int main() {",
             "namespace k = tribowire::key;", "const double v[3] = {0.1, -2e-300, 3};",
             'printf("%s\\n", tribocoupler::Header(tribowire::msg::checks).num(k::exchange, 12)'
             '.text(k::role, "a\\"b\\\\c").nums(k::impulse, v, 3).nums(k::p_particles, v, 0)'
             '.json(k::lost_at, "[[1,2,3]]").num(k::dt, 1e-6).str().c_str());']
    lines += [f'printf("%s\\n", tribowire::key::{k});' for k in keys]
    lines.append("return 0; }")
    prog.write_text("\n".join(lines) + "\n")
    exe = tmp_path / "hdr"
    subprocess.run(["g++", "-std=c++11", f"-I{WIRE}", str(prog), "-o", str(exe), "-ldl"], check=True, timeout=120)
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    h = json.loads(out[0])
    assert list(h) == ["type", "exchange", "role", "impulse", "p_particles", "lost_at", "dt"]
    assert h == {"type": "checks", "exchange": 12, "role": 'a"b\\c', "impulse": [0.1, -2e-300, 3.0],
                 "p_particles": [], "lost_at": [[1, 2, 3]], "dt": 1e-6}
    assert out[1:] == keys


def test_no_layout_written_out_by_hand():
    """The clients take the column counts and message names from tribo_wire.h, not literals;
    both clients (fix cfd/coupling, the gas solvers' coupler) write their headers only through
    tribocoupler::Header with tribowire::key (no escaped quote in their source), and read every
    header key through tribowire::key (no quoted key in a json_number or json_string call)."""
    fix = (ROOT / "liggghts-plugin/src/fix_cfd_coupling.cpp").read_text()
    gas = (ROOT / "cfd-coupler/solver/common/triboGasCoupler.H").read_text()
    assert '\\"' not in fix and "tc::Header(tribowire::msg::" in fix
    assert '\\"' not in gas and "tribocoupler::Header(tribowire::msg::" in gas
    for text in (fix, gas):
        for name in wire.SPEC["messages"]:
            assert f'\\"type\\":\\"{name}\\"' not in text, name
    assert "row[8]" not in fix and "* 7 *" not in fix
    import re
    for text in (fix, gas):
        assert not re.findall(r'json_(?:number|string)\([^,()]+,\s*"', text)
        assert re.findall(r'json_(?:number|string)\([^,()]+,\s*(?:k|tribowire::key)::\w+', text)
    assert not (ROOT / "cfd-coupler/solver/triboGasFoam/triboCouplerClient.H").exists()
