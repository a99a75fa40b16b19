"""The schema export (python/comanip_plots/schema.json, from the core's tables) against
what the Rust side builds from it: Python's resolved fleet equals the start values of the
FMUs' parameters (the Rust loader's values), and its CSV columns equal the native CSV's."""
import tomllib

import pytest

from conftest import FLEETS, FMU_DIR, ROOT, Unit, fmu_path, read_csv

import sys
sys.path.insert(0, str(ROOT / "python"))
from comanip_plots import schema  # noqa: E402


def resolved(fleet):
    with open(ROOT / "examples" / "fleets" / f"{fleet}.toml", "rb") as f:
        return schema.resolve(tomllib.load(f))


def expected_params(res, model):
    """name → value of every parameter FMU `model` exposes, named independently of
    fmu/src/table.rs (DESIGN §7.2): `section.key[c]`, `robot[i].key[c]`,
    `robot[i].arm[j].key[c]`, shapes `[k,c]`, broadcast rows as one variable."""
    out = {}
    for row in (r for r in schema.PARAMS if r["fmu"] == model):
        places = []
        if row["scope"] == "fleet":
            places.append((row["section"] + ".", res[row["section"]]))
        for i, r in enumerate(res["robot"], 1):
            if row["scope"] == "robot":
                places.append((f"robot[{i}].", r, r["platform"]))
            for j, a in enumerate(r["arm"], 1):
                if row["scope"] == "arm":
                    places.append((f"robot[{i}].arm[{j}].", a))
        for place in places:
            prefix, table = place[0], place[1]
            w = row["when"]
            if "platform" in w and place[2] != w["platform"]:
                continue
            if "trajectory" in w and res["trajectory"]["kind"] not in w["trajectory"]:
                continue
            v = table[row["key"]]
            key = row["fmu_key"] or row["key"]
            if isinstance(v, (int, float)):
                out[prefix + key] = float(v)
            elif row["shape"]["kind"] == "shapes":
                for k, triple in enumerate(v, 1):
                    for c, x in enumerate(triple, 1):
                        out[f"{prefix}{key}[{k},{c}]"] = float(x)
            elif "," in key:
                for name, x in zip(key.split(","), v):
                    out[prefix + name] = float(x)
            else:
                for c, x in enumerate(v, 1):
                    out[f"{prefix}{key}[{c}]"] = float(x)
    return out


@pytest.mark.parametrize("fleet", FLEETS)
@pytest.mark.parametrize("model", ["controller", "plant"])
def test_resolved_fleet_equals_the_fmu_start_values(fleet, model, tmpdir_path):
    u = Unit(fmu_path(fleet, model), tmpdir_path)
    got = {v.name: float(v.start) for v in u.md.modelVariables
           if v.causality == "parameter" and v.type == "Real"}
    want = expected_params(resolved(fleet), model)
    assert got.keys() == want.keys()
    for name, x in want.items():
        assert got[name] == pytest.approx(x, rel=1e-15, abs=0.0), name


@pytest.mark.parametrize("fleet", FLEETS)
def test_csv_columns_equal_the_native_csv(fleet):
    native = read_csv(FMU_DIR / fleet / "native.csv")
    assert schema.csv_columns(resolved(fleet)) == list(native)


def test_defaults_match_the_documented_ones():
    res = schema.resolve({"robot": [{"platform": "unicycle", "arm": [{"links": [0.1, 0.3, 0.3, 0.1]}]},
                                     {"platform": "unicycle", "arm": [{"links": [0.1, 0.3, 0.3, 0.1]}]}],
                          "formation": {"shape": [[1.0, 0.0, 0.0]]}})
    assert res["gains"]["k1"] == 0.5 and res["control"]["mode"] == "robust"
    assert res["robot"][0]["height"] == 0.0 and res["robot"][0]["pose"] == [0.0, 0.0, 0.0]
    assert res["simulation"]["duration"] == 60.0  # hold: no laps
    arm = res["robot"][0]["arm"][0]
    assert arm["q_nominal"] == arm["q"] == [0.0] * 4
    assert arm["reach"] == pytest.approx(0.7)  # straight arm: l2 + l3 + l4
