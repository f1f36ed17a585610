"""One source of defaults: the dataclass defaults of srmyade.config are the paper preset."""
import dataclasses

from srmyade.config import Config, _build, load_config, load_preset_dict


def _leaves(obj, prefix=""):
    if dataclasses.is_dataclass(obj):
        for fl in dataclasses.fields(obj):
            yield from _leaves(getattr(obj, fl.name), f"{prefix}.{fl.name}" if prefix else fl.name)
    elif isinstance(obj, list) and obj and dataclasses.is_dataclass(obj[0]):
        for i, item in enumerate(obj):
            yield from _leaves(item, f"{prefix}[{i}]")
    else:
        yield prefix, obj


def test_dataclass_defaults_equal_the_paper_preset():
    defaults = dict(_leaves(Config()))
    # the preset file itself, before the calibrated profile overlays its calibration file
    paper = dict(_leaves(_build(Config, load_preset_dict("paper"))))
    assert defaults.keys() == paper.keys()
    differ = {k: (defaults[k], paper[k]) for k in defaults if defaults[k] != paper[k]}
    assert differ == {}, f"config.py defaults and presets/paper.yaml disagree: {differ}"


def test_the_calibrated_profile_changes_only_what_the_calibration_file_sets():
    raw = dict(_leaves(_build(Config, load_preset_dict("paper"))))
    cal = dict(_leaves(load_config("paper")))
    changed = {k for k in raw if raw[k] != cal[k]}
    assert changed == {"materials.block.bond_tensile_mpa", "materials.block.bond_shear_mpa",
                       "materials.soil.friction", "materials.soil.young_mpa", "materials.soil.rolling"}


def test_paper_preset_sets_every_key():
    """paper.yaml spells out every key (it is the user's reference), none left to a default."""
    from importlib import resources

    import yaml

    text = resources.files("srmyade.presets").joinpath("paper.yaml").read_text()
    data = yaml.safe_load(text)

    def missing(obj, d, prefix):
        out = []
        for fl in dataclasses.fields(obj):
            key = f"{prefix}{fl.name}"
            if fl.name not in d:
                out.append(key)
                continue
            sub = getattr(obj, fl.name)
            if dataclasses.is_dataclass(sub) and isinstance(d[fl.name], dict):
                out += missing(sub, d[fl.name], key + ".")
        return out

    skip = {"base", "name"}
    assert [k for k in missing(Config(), data, "") if k not in skip] == []
