"""What a release FMU carries besides its binaries, checked against independent
sources (Cargo.toml, the fleet file read with tomllib, git, fmpy's reader, Python's
HTML parser and Pillow): metadata, DefaultExperiment, type definitions, the
generated documentation and icon, the ZIP itself, and the GUID guard."""
import datetime
import html.parser
import math
import os
import subprocess
import tomllib
import zipfile

import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave
from PIL import Image

from conftest import FLEETS, ROOT, Unit, fmu_path

KINDS = ["controller", "plant"]
TYPES = {"m": "Length", "rad": "Angle", "m/s": "Velocity", "rad/s": "AngularVelocity"}


def workspace_package():
    with open(ROOT / "Cargo.toml", "rb") as f:
        return tomllib.load(f)["workspace"]["package"]


def fleet_file(fmu):
    with zipfile.ZipFile(fmu) as z:
        return tomllib.loads(z.read("resources/fleet.toml").decode())


def build_time():
    """What the packager stamps: SOURCE_DATE_EPOCH, else the HEAD commit time."""
    if os.environ.get("SOURCE_DATE_EPOCH"):
        return int(os.environ["SOURCE_DATE_EPOCH"])
    out = subprocess.run(["git", "log", "-1", "--format=%ct", "HEAD"], cwd=ROOT,
                         capture_output=True, text=True, check=True).stdout
    return int(out.strip())


@pytest.mark.parametrize("fleet", FLEETS)
@pytest.mark.parametrize("kind", KINDS)
def test_metadata_and_default_experiment(fleet, kind):
    fmu = fmu_path(fleet, kind)
    md = read_model_description(str(fmu))
    pkg = workspace_package()
    assert md.version == pkg["version"]
    assert md.license == pkg["license"]
    assert md.author and md.copyright
    stamp = datetime.datetime.fromisoformat(md.generationDateAndTime)
    assert stamp.tzinfo is not None and stamp.timestamp() == build_time()
    sim = fleet_file(fmu).get("simulation", {})
    de = md.defaultExperiment
    assert float(de.startTime) == 0.0
    assert float(de.stopTime) == sim["duration"]
    assert float(de.stepSize) == sim["step"]


@pytest.mark.parametrize("kind", KINDS)
def test_declared_types_and_display_unit(kind):
    md = read_model_description(str(fmu_path("paper-3", kind)))
    types = {t.name: t for t in md.typeDefinitions}
    seen = set()
    for v in md.modelVariables:
        if v.type == "Real" and v.unit in TYPES:
            assert v.declaredType is not None and v.declaredType.name == TYPES[v.unit], v.name
            assert types[TYPES[v.unit]].unit == v.unit
            seen.add(v.unit)
    assert seen == set(TYPES) if kind == "controller" else seen >= {"m", "rad"}
    assert types["Angle"].displayUnit == "deg"
    rad = next(u for u in md.unitDefinitions if u.name == "rad")
    deg = next(d for d in rad.displayUnits if d.name == "deg")
    assert math.isclose(float(deg.factor), 180 / math.pi, rel_tol=1e-15)


class Cells(html.parser.HTMLParser):
    """Table rows of an HTML page as lists of cell texts, and all text."""

    def __init__(self):
        super().__init__()
        self.rows, self.text, self._row, self._cell = [], [], None, None

    def handle_starttag(self, tag, attrs):
        if tag == "tr":
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None:
            self._row.append("".join(self._cell).strip())
            self._cell = None
        elif tag == "tr" and self._row is not None:
            self.rows.append(self._row)
            self._row = None

    def handle_data(self, data):
        self.text.append(data)
        if self._cell is not None:
            self._cell.append(data)


@pytest.mark.parametrize("fleet", FLEETS)
@pytest.mark.parametrize("kind", KINDS)
def test_documentation_lists_every_variable(fleet, kind, tmpdir_path):
    fmu = fmu_path(fleet, kind)
    md = read_model_description(str(fmu))
    with zipfile.ZipFile(fmu) as z:
        page = z.read("documentation/index.html").decode()
        toml_text = z.read("resources/fleet.toml").decode()
    p = Cells()
    p.feed(page)
    rows = {r[0]: r for r in p.rows if r}
    for v in md.modelVariables:
        row = rows.get(v.name)
        assert row is not None, f"{v.name} not documented"
        assert str(v.valueReference) in row and (v.unit or "") in row and v.description in row
    # the by-name connections, counted independently from both model descriptions
    ctrl = Unit(fmu_path(fleet, "controller"), tmpdir_path)
    plant = Unit(fmu_path(fleet, "plant"), tmpdir_path)
    n = sum(x in plant.outputs for x in ctrl.inputs) + sum(x in ctrl.outputs for x in plant.inputs)
    assert n == len(ctrl.inputs) + len(plant.inputs)
    assert sum(1 for r in p.rows if len(r) == 3 and r[1] in ctrl.vr and r[0] != "from") == n
    text = "".join(p.text)
    assert toml_text in text and md.guid in text


@pytest.mark.parametrize("fleet", FLEETS)
def test_icon(fleet, tmp_path):
    icons = []
    for kind in KINDS:
        with zipfile.ZipFile(fmu_path(fleet, kind)) as z:
            icons.append(z.read("model.png"))
            z.extract("model.png", tmp_path / kind)
    assert icons[0] == icons[1]
    img = Image.open(tmp_path / "controller" / "model.png")
    img.load()  # decodes every row: CRCs and the zlib stream must be right
    assert img.size == (128, 128) and img.mode == "RGB"
    assert len(img.getcolors(maxcolors=1 << 16)) >= 5


@pytest.mark.parametrize("kind", KINDS)
def test_zip_entries_deflated_and_stamped(kind):
    fmu = fmu_path("paper-2", kind)
    md = read_model_description(str(fmu))
    t = datetime.datetime.fromisoformat(md.generationDateAndTime)
    want = (t.year, t.month, t.day, t.hour, t.minute, t.second - t.second % 2)
    with zipfile.ZipFile(fmu) as z:
        assert z.testzip() is None
        infos = z.infolist()
        names = [i.filename for i in infos]
        assert names[0] == "modelDescription.xml"
        assert {"model.png", "documentation/index.html", "resources/fleet.toml"} <= set(names)
        for i in infos:
            assert i.compress_type == zipfile.ZIP_DEFLATED, i.filename
            assert i.date_time == want, i.filename


def test_edited_fleet_file_is_refused(tmpdir_path):
    """The GUID covers resources/fleet.toml (not the packaging time): an edited copy
    refuses to instantiate, saying why."""
    from test_fmu_misuse import MESSAGES, callbacks, last_error
    u = Unit(fmu_path("paper-2", "controller"), tmpdir_path)
    path = os.path.join(u.dir, "resources", "fleet.toml")
    with open(path) as f:
        text = f.read()
    assert "k1 = 0.5" in text
    with open(path, "w") as f:
        f.write(text.replace("k1 = 0.5", "k1 = 0.6"))
    MESSAGES.clear()
    s = u.slave("edited")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(callbacks=callbacks())
    assert "wrong GUID" in last_error() and "expects" in last_error()
    s.freeLibrary()
