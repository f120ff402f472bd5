"""The one reader of ASCII OpenFOAM field files (cfd-coupler/tribocoupler/foamfield.py) on hand-written
files in the layouts OpenFOAM v1912 writes (uniform, nonuniform List<scalar> / List<vector> in long and
one-line form, the compact N{V} form, an empty list) and on broken ones, whose errors name the file and
the token; and on a field written by OpenFOAM itself (postProcess writeCellCentres of a blockMesh).
Also its polyMesh readers (points, faces, boundary) on hand-written files and on blockMesh's."""
import subprocess
import sys

import numpy as np
import pytest

from harness import ROOT

sys.path.insert(0, str(ROOT / "cfd-coupler"))
from tribocoupler import foamfield as ff  # noqa: E402

HEAD = """/*--------------------------------*- C++ -*----------------------------------*\\
  =========                 |
  \\\\      /  F ield         | OpenFOAM: The Open Source CFD Toolbox
\\*---------------------------------------------------------------------------*/
FoamFile
{
    version     2.0;
    format      ascii;
    class       %s;
    location    "0.5";
    object      %s;
}
// * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * * //

dimensions      [0 1 -1 0 0 0 0];
"""

SCALAR = HEAD % ("volScalarField", "p") + """
internalField   nonuniform List<scalar>
12
(
1e+05
100000.5
-3.25e-07
0
7
8
9
10
11
12
13
.5
)
;

boundaryField
{
    inlet
    {
        type            fixedValue;
        value           uniform 2;
    }
    outlet   // a comment
    {
        type            zeroGradient;
    }
    walls
    {
        type            calculated;
        value           nonuniform List<scalar> 3(4 5 6);
    }
    "(front|back)"
    {
        type            empty;
    }
    coded
    {
        type            uniformFixedValue;
        uniformValue    table ( (0 1) (1 2) );
        value           nonuniform List<scalar> 4{-1.5};
    }
    #includeEtc "caseDicts/setConstraintTypes"
}
"""

VECTOR = HEAD % ("volVectorField", "U") + """
internalField   nonuniform List<vector>
11
(
(1 2 3)
(-4e-3 5.5 6)
(0 0 0)
(0 0 1)
(0 0 2)
(0 0 3)
(0 0 4)
(0 0 5)
(0 0 6)
(0 0 7)
(0 0 8)
)
;

boundaryField
{
    inlet { type fixedValue; value nonuniform List<vector> 2((1 0 0) (2 0 0)); }
    outlet { type fixedValue; value nonuniform List<vector> 0(); }
    walls { type noSlip; }
}
"""


def write(tmp_path, name, text):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_nonuniform_scalar_and_its_boundary(tmp_path):
    p = write(tmp_path, "p", SCALAR)
    f = ff.read(p)
    assert not f.uniform and f.ncomp == 1 and len(f.rows) == 12
    assert f.rows[:4] == [(1e5,), (100000.5,), (-3.25e-7,), (0.0,)] and f.rows[-1] == (0.5,)
    a = ff.array(p, 1)
    assert a.shape == (12, 1) and a[4, 0] == 7.0
    b = ff.boundary(p)
    assert list(b) == ["inlet", "outlet", "walls", "(front|back)", "coded"]
    assert b["inlet"].type == "fixedValue" and b["inlet"].value.uniform and b["inlet"].value.rows == [(2.0,)]
    assert b["outlet"].type == "zeroGradient" and b["outlet"].value is None
    assert b["walls"].value.rows == [(4.0,), (5.0,), (6.0,)]
    assert b["(front|back)"].type == "empty"
    assert b["coded"].value.rows == [(-1.5,)] * 4 and not b["coded"].value.uniform   # N{V}


def test_nonuniform_vector_one_line_lists_and_empty(tmp_path):
    p = write(tmp_path, "U", VECTOR)
    f = ff.read(p)
    assert f.ncomp == 3 and len(f.rows) == 11
    assert f.rows[0] == (1.0, 2.0, 3.0) and f.rows[1] == (-4e-3, 5.5, 6.0) and f.rows[10] == (0.0, 0.0, 8.0)
    assert ff.array(p).shape == (11, 3) and ff.array(p, 3, 11).shape == (11, 3)
    for n in (10, 12):       # a nonuniform field of another size than asked for
        with pytest.raises(ff.FieldError, match=f"11 values, expected {n}"):
            ff.array(p, 3, n)
        with pytest.raises(ff.FieldError, match=f"11 values, expected {n}"):
            ff.values(p, n)
    with pytest.raises(ff.FieldError, match="3 components, expected 1"):
        ff.array(p, 1)
    b = ff.boundary(p)
    assert b["inlet"].value.rows == [(1.0, 0.0, 0.0), (2.0, 0.0, 0.0)]
    assert b["outlet"].value.rows == [] and b["walls"].value is None


def test_uniform_and_compact_internal_fields(tmp_path):
    s = write(tmp_path, "T", HEAD % ("volScalarField", "T") + "internalField uniform 300.5;\n"
              "boundaryField { walls { type zeroGradient; } }\n")
    assert ff.read(s).uniform and ff.values(s) == [(300.5,)] and ff.values(s, 3) == [(300.5,)] * 3
    v = write(tmp_path, "U0", HEAD % ("volVectorField", "U") + "internalField uniform (0 -1 2.5e1);\n")
    assert ff.values(v) == [(0.0, -1.0, 25.0)]
    c = write(tmp_path, "Uc", HEAD % ("volVectorField", "U") + "internalField nonuniform List<vector> 3{(1 2 3)};\n")
    assert ff.values(c) == [(1.0, 2.0, 3.0)] * 3
    d, m = ff.max_diff(s, write(tmp_path, "T2", "internalField nonuniform List<scalar> 2(300 301);"))
    assert d == 0.5 and m == 300.5


@pytest.mark.parametrize("body, token", [
    ("internalField nonuniform List<scalar> 3(1 2 x);", "x"),
    ("internalField nonuniform List<scalar> 3(1 2 1_0);", "1_0"),
    ("internalField nonuniform List<scalar> 3(1 2 nan);", "nan"),
    ("internalField uniform $p0;", "$p0"),
    ("internalField nonuniform List<scalar> 4(1 2 3);", "size 4 has 3"),
    ("internalField nonuniform List<vector> 2((1 2 3) (4 5));", "different lengths"),
    ("internalField nonuniform List<scalar> 2(1 2)", "expected ';'"),
    ("internalField nonuniform 2(1 2);", "List<type>"),
    ("internalField something 1;", "something"),
    ("dimensions [0 0 0 0 0 0 0];", "no internalField"),
    ("FoamFile { format binary; }\ninternalField uniform 0;", "format binary"),
])
def test_errors_name_the_file_and_the_token(tmp_path, body, token):
    p = write(tmp_path, "bad", body + "\n")
    with pytest.raises(ff.FieldError) as e:
        ff.read(p)
    assert str(p) in str(e.value) and token in str(e.value), str(e.value)


def test_boundary_errors(tmp_path):
    p = write(tmp_path, "b", "internalField uniform 0;\nboundaryField { inlet { type fixedValue; value uniform; } }\n")
    with pytest.raises(ff.FieldError, match="expected a number, found ';'"):
        ff.boundary(p)
    with pytest.raises(ff.FieldError, match="no boundaryField"):
        ff.boundary(write(tmp_path, "c", "internalField uniform 0;\n"))


POINTS = HEAD.split("dimensions")[0].replace("%s", "vectorField", 1).replace("%s", "points") + """
4
(
(0 0 0)
(1.5e-3 0 0)
(1.5e-3 -2 0.25)
(0 1 0)
)
"""

FACES = HEAD.split("dimensions")[0].replace("%s", "faceList", 1).replace("%s", "faces") + """
3
(
4(0 1 2 3)
3(0 1 2)
5(3 2 1 0 2)
)
"""

BOUNDARY = HEAD.split("dimensions")[0].replace("%s", "polyBoundaryMesh", 1).replace("%s", "boundary") + """
2
(
    inlet
    {
        type            patch;
        nFaces          2;
        startFace       1;
    }
    walls
    {
        type            wall;
        inGroups        1(wall);
        nFaces          0;
        startFace       3;
    }
)
"""


OWNER = HEAD.split("dimensions")[0].replace("%s", "labelList", 1).replace("%s", "owner") + """
5
(
0
0
1
12
3
)
"""


def test_polymesh_files(tmp_path):
    assert ff.labels(write(tmp_path, "owner", OWNER)).tolist() == [0, 0, 1, 12, 3]
    assert ff.labels(write(tmp_path, "cellLevel", OWNER.split("5\n(")[0] + "4{2}\n")).tolist() == [2] * 4

    P = ff.points(write(tmp_path, "points", POINTS))
    assert P.shape == (4, 3) and P[1, 0] == 1.5e-3 and P[2].tolist() == [1.5e-3, -2.0, 0.25]
    assert ff.faces(write(tmp_path, "faces", FACES)) == [[0, 1, 2, 3], [0, 1, 2], [3, 2, 1, 0, 2]]
    b = ff.patches(write(tmp_path, "boundary", BOUNDARY))
    assert list(b) == ["inlet", "walls"]
    assert b["inlet"] == {"type": "patch", "nFaces": 2, "startFace": 1}
    assert b["walls"] == {"type": "wall", "inGroups": "1(wall)", "nFaces": 0, "startFace": 3}


@pytest.mark.parametrize("reader, text, token", [
    ("points", POINTS.replace("(0 1 0)", "(0 1)"), "different lengths"),
    ("points", POINTS.replace("(0 1 0)", "(0 1 x)"), "'x'"),
    ("points", POINTS.replace("\n4\n", "\n5\n"), "size 5 has 4"),
    ("points", POINTS.replace("(0 0 0)", "(0 0 0 0)").replace("(1.5e-3 0 0)", "(1 0 0 0)")
     .replace("(1.5e-3 -2 0.25)", "(1 0 0 0)").replace("(0 1 0)", "(1 0 0 0)"), "4 components, expected 3"),
    ("points", POINTS.replace("format      ascii", "format      binary"), "format binary"),
    ("faces", FACES.replace("3(0 1 2)", "3(0 1)"), "expected 3 labels of face 1"),
    ("faces", FACES.replace("3(0 1 2)", "3(0 -1 2)"), "'-1'"),
    ("faces", FACES.replace("\n3\n", "\n4\n"), "expected the size of face 3"),
    ("faces", FACES.replace("faceList", "faceCompactList"), "faceCompactList"),
    ("faces", FACES + "junk\n", "'junk'"),
    ("labels", OWNER.replace("12", "1e1"), "expected 5 labels, found '1e1'"),
    ("labels", OWNER.replace("\n5\n", "\n6\n"), "expected 6 labels, found ')'"),
    ("labels", OWNER.split("5\n(")[0] + "4{-2}\n", "expected a label, found '-2'"),
    ("patches", BOUNDARY.replace("startFace       1;", "startFace       1.5;"), "startFace must be a label"),
    ("patches", BOUNDARY.replace("        nFaces          0;\n", ""), "nFaces must be a label, found 'nothing'"),
])
def test_polymesh_errors_name_the_file_and_the_token(tmp_path, reader, text, token):
    p = write(tmp_path, reader, text)
    with pytest.raises(ff.FieldError) as e:
        getattr(ff, reader)(p)
    assert str(p) in str(e.value) and token in str(e.value), str(e.value)


def test_a_field_openfoam_wrote(tmp_path):
    """writeCellCentres of a 3 x 2 x 1 blockMesh of the unit box: the centres are known."""
    case = tmp_path / "box"
    (case / "system").mkdir(parents=True)
    (case / "constant").mkdir()
    (case / "system" / "controlDict").write_text(
        "FoamFile { version 2.0; format ascii; class dictionary; object controlDict; }\n"
        "application none; startFrom startTime; startTime 0; stopAt endTime; endTime 1; deltaT 1;\n"
        "writeControl timeStep; writeInterval 1; writeFormat ascii; writePrecision 12;\n")
    for name, body in (("fvSchemes", "ddtSchemes {} gradSchemes {} divSchemes {} laplacianSchemes {} "
                                      "interpolationSchemes { default linear; } snGradSchemes {}"),
                       ("fvSolution", "")):
        (case / "system" / name).write_text(
            f"FoamFile {{ version 2.0; format ascii; class dictionary; object {name}; }}\n{body}\n")
    (case / "system" / "blockMeshDict").write_text(
        "FoamFile { version 2.0; format ascii; class dictionary; object blockMeshDict; }\n"
        "vertices ((0 0 0) (3 0 0) (3 2 0) (0 2 0) (0 0 1) (3 0 1) (3 2 1) (0 2 1));\n"
        "blocks (hex (0 1 2 3 4 5 6 7) (3 2 1) simpleGrading (1 1 1));\n"
        "boundary ( walls { type wall; faces ((0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2) (0 3 2 1) (4 5 6 7)); } );\n")
    r = subprocess.run(["bash", "-c", f". {ROOT}/cfd-coupler/openfoam-env.sh && cd {case} && blockMesh && "
                       "postProcess -constant -func writeCellCentres"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stdout[-2000:] + r.stderr[-2000:]
    C = ff.array(case / "constant" / "C", 3)
    want = np.array([(i + 0.5, j + 0.5, 0.5) for j in range(2) for i in range(3)])
    assert np.abs(C - want).max() < 1e-12
    walls = ff.boundary(case / "constant" / "C")["walls"]
    assert walls.type == "calculated" and len(walls.value.rows) == 2 * (3 * 2 + 3 * 1 + 2 * 1)
    # the polyMesh blockMesh wrote: 4 x 3 x 2 points on the unit grid, 7 internal faces (2 x 2 + 3 x 1)
    # then the 22 wall faces, each a quad whose points span a unit square
    mesh = case / "constant" / "polyMesh"
    P = ff.points(mesh / "points")
    assert sorted(map(tuple, P.tolist())) == [(i, j, k) for i in range(4) for j in range(3) for k in range(2)]
    F = ff.faces(mesh / "faces")
    assert ff.patches(mesh / "boundary") == {"walls": {"type": "wall", "inGroups": "1(wall)",
                                                       "nFaces": 22, "startFace": 7}}
    assert len(F) == 29 and all(len(f) == 4 for f in F)
    own, nei = ff.labels(mesh / "owner"), ff.labels(mesh / "neighbour")
    # every hex of the 6 has 6 faces; an internal face's owner is the lower cell label
    assert len(own) == 29 and len(nei) == 7 and np.all(own[:7] < nei)
    assert (np.bincount(own, minlength=6) + np.bincount(nei, minlength=6)).tolist() == [6] * 6

    assert all(sorted(np.ptp(P[f], axis=0).tolist()) == [0.0, 1.0, 1.0] for f in F)
