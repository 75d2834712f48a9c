"""Bounded reading: a file cannot make the reader hang or exhaust memory."""
import pytest

from dimsym.errors import InputError
from dimsym.io import reading
from dimsym.io.reading import read_document


def _bomb(levels: int = 9) -> str:
    """The 'billion laughs': each alias repeats the previous list nine times."""
    text = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n"
    for i in range(1, levels):
        text += f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]\n"
    return text + f"bodies: *a{levels - 1}\n"


@pytest.mark.parametrize("name, text, words", [
    ("bomb.yaml", _bomb(), "at most 50000 values"),
    ("recursive.yaml", "bodies: &a [*a]\n", "refers to the value that contains it"),
    ("recursive_map.yaml", "bodies:\n  - &r {name: a, sub: [*r]}\n", "bodies[0].sub[0]"),
    ("aliases.yaml", "a: &a 1\nb: [" + ", ".join(["*a"] * 101) + "]\n", "at most 100 YAML aliases"),
    ("deep.yaml", "bodies: " + "[" * 100 + "]" * 100 + "\n", "nested at most 32 deep"),
    ("deeper.yaml", "bodies: " + "[" * 5000 + "]" * 5000 + "\n", "nesting depth"),
    ("deep_block.yaml", "".join("  " * i + "- \n" for i in range(40)), "nested at most 32 deep"),
    ("deep.json", '{"bodies": ' + "[" * 100_000 + "]" * 100_000 + "}", "nested at most 32 deep"),
    ("deep.toml", "a = " + "[" * 5000 + "]" * 5000 + "\n", "nested at most 32 deep"),
    ("twice.json", '{"bodies": 1, "bodies": 2}', "given twice"),
    ("nan.json", '{"bodies": NaN}', "not a valid JSON"),
    ("key.yaml", "? [a, b]\n: 1\n", "plain keys"),
    ("syntax.yaml", "bodies: [\n", "not a valid YAML"),
    ("syntax.json", "{", "not a valid JSON"),
    ("syntax.toml", "a = ", "not a valid TOML"),
    ("python.yaml", "bodies: !!python/object/apply:os.system ['true']\n", "not a valid YAML"),
    ("case.txt", "bodies: []\n", "expected a .yaml"),
])
def test_hostile_documents_are_refused_with_the_file_named(tmp_path, name, text, words):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(InputError) as info:
        read_document(path)
    assert str(info.value).startswith(str(path)) and words in str(info.value)


def test_aliases_within_bounds_still_read(tmp_path):
    path = tmp_path / "ok.yaml"
    path.write_text("row: &r {joint: revolute}\nbodies: [*r, *r]\n")
    data, lines = read_document(path)
    assert data["bodies"] == [{"joint": "revolute"}] * 2 and lines[("bodies",)] == 2


def test_files_that_are_not_utf8_text_or_too_large(tmp_path):
    latin = tmp_path / "latin.yaml"
    latin.write_bytes("name: robot\nnote: caf\xe9\n".encode("latin-1"))
    with pytest.raises(InputError, match=r"latin.yaml:2: expected UTF-8 text; byte 0xe9"):
        read_document(latin)
    bom = tmp_path / "bom.yaml"
    bom.write_bytes("\ufeffname: robot\n".encode("utf-8"))
    assert read_document(bom)[0] == {"name": "robot"}
    big = tmp_path / "big.yaml"
    big.write_bytes(b"#" * (reading.MAX_FILE_BYTES + 1))
    with pytest.raises(InputError, match="at most 2 MiB"):
        read_document(big)


def test_a_result_file_has_bounds_of_its_own(tmp_path):
    """dimsym's results are larger than any mechanism file (a 96-joint chain's: 13 MiB, 200 000
    values), and still bounded: MAX_RESULT_BYTES, MAX_RESULT_VALUES."""
    many = tmp_path / "many.json"
    many.write_text("[" + ",".join(["0"] * (reading.MAX_VALUES + 1)) + "]")
    with pytest.raises(InputError, match=f"at most {reading.MAX_VALUES} values"):
        read_document(many)
    assert len(read_document(many, result=True)[0]) == reading.MAX_VALUES + 1
    listed = tmp_path / "many.yaml"
    listed.write_text("".join("- 0\n" for _ in range(reading.MAX_VALUES + 1)))
    with pytest.raises(InputError, match=f"at most {reading.MAX_VALUES} values"):
        read_document(listed)
    assert len(read_document(listed, result=True)[0]) == reading.MAX_VALUES + 1
    too_many = tmp_path / "too_many.json"
    too_many.write_text("[" + ",".join(["0"] * (reading.MAX_RESULT_VALUES + 1)) + "]")
    with pytest.raises(InputError, match=f"at most {reading.MAX_RESULT_VALUES} values"):
        read_document(too_many, result=True)
    big = tmp_path / "big.json"
    big.write_bytes(b" " * (reading.MAX_RESULT_BYTES + 1))
    with pytest.raises(InputError, match="at most 64 MiB"):
        read_document(big, result=True)


def test_folders_and_missing_files(tmp_path):
    (tmp_path / "dir.yaml").mkdir()
    with pytest.raises(InputError, match=r"cannot read the file \(it is a folder\)"):
        read_document(tmp_path / "dir.yaml")
    with pytest.raises(InputError, match=r"cannot read the file \(no such file\)"):
        read_document(tmp_path / "none.yaml")
