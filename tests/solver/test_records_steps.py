"""Issue 22 item 4: the steps of reading a manifest (``parse_manifest``) and a LabVIEW file (``read_lvm_record``),
each alone, against inputs written here (the values a step must find are the ones the text states), and each
refusal naming the key or the file's line where the problem is."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from cablelink.solver.parameters import ParameterError, Rig
from cablelink.solver.records import clock, lvm, manifest
from cablelink.solver.records.files import RawRecord

# Table 1 of the paper, as the shipped scenario tang2021-steel states it (not read from the code)
STEEL_EI, STEEL_MP, STEEL_K = 0.1775, 0.01, 3700.0


def refusal(call, *args, **kwargs) -> ParameterError:
    with pytest.raises(ParameterError) as err:
        call(*args, **kwargs)
    return err.value


# ------------------------------------------------------------------ the manifest's steps, one at a time

def test_manifest_table_reads_toml_and_names_an_unknown_top_level_key():
    assert manifest.manifest_table('title = "t"\n[[record]]\nname = "a"\n', "m.toml") == \
        {"title": "t", "record": [{"name": "a"}]}
    err = refusal(manifest.manifest_table, 'titel = "t"\n', "m.toml")
    assert err.name == "m.toml:titel" and err.reason.startswith("unknown key")
    assert refusal(manifest.manifest_table, "title = \n", "m.toml").reason.startswith("is not valid TOML")


def test_scenario_rig_of_a_shipped_name_a_file_beside_and_none(tmp_path):
    rig = manifest.scenario_rig("tang2021-steel", tmp_path, "m.toml", True)
    assert (rig.EI, rig.mp, rig.k, rig.cables) == (STEEL_EI, STEEL_MP, STEEL_K, True)
    (tmp_path / "mine.toml").write_text("[rig]\nEI = 0.1\nrho = 0.2\nL = 0.5\nmp = 0.02\nJp = 1e-3\nD = 0.1\n"
                                        "k = 100.0\ncables = false\n")
    own = manifest.scenario_rig("mine.toml", tmp_path, "m.toml", True)
    assert (own.EI, own.L, own.mp, own.cables) == (0.1, 0.5, 0.02, False)
    # a name that is no shipped scenario is a file of that name beside the manifest, else refused
    (tmp_path / "lab-rig").write_text((tmp_path / "mine.toml").read_text())
    assert manifest.scenario_rig("lab-rig", tmp_path, "m.toml", True).L == 0.5
    assert refusal(manifest.scenario_rig, "no-such-rig", tmp_path, "m.toml", True).name == "m.toml:scenario"
    assert manifest.scenario_rig(None, tmp_path, "m.toml", True) is None
    assert refusal(manifest.scenario_rig, "../x.toml", tmp_path, "m.toml", True).name == "m.toml:scenario"
    assert refusal(manifest.scenario_rig, "", tmp_path, "m.toml", True).name == "m.toml:scenario"


def test_record_tables_needs_an_array_of_tables():
    assert manifest.record_tables({"record": [{"name": "a"}]}, "m.toml") == [{"name": "a"}]
    assert refusal(manifest.record_tables, {}, "m.toml").reason == "no [[record]] tables"
    assert refusal(manifest.record_tables, {"record": []}, "m.toml").reason == "no [[record]] tables"
    assert refusal(manifest.record_tables, {"record": {"name": "a"}}, "m.toml").name == "m.toml:record"


def test_check_record_keys_sends_a_parameter_to_its_table_and_hints_a_near_key():
    manifest.check_record_keys({"name": "a", "file": "a.csv", "t_start": 1.0}, "w")
    assert refusal(manifest.check_record_keys, {"EI": 1.0}, "w").reason == "parameters go in [record.params]"
    near = refusal(manifest.check_record_keys, {"fmaxx": 1.0}, "w")
    assert near.name == "w.fmaxx" and "did you mean fmax?" in near.reason
    assert refusal(manifest.check_record_keys, [1, 2], "w").reason == "must be a table"


def test_record_name_defaults_to_its_number_and_refuses_a_duplicate():
    assert manifest.record_name({}, "w", 3, set()) == "record-3"
    assert manifest.record_name({"name": "tap"}, "w", 1, {"other"}) == "tap"
    assert refusal(manifest.record_name, {"name": "tap"}, "w", 2, {"tap"}).reason == "duplicate record name 'tap'"
    assert refusal(manifest.record_name, {"name": " "}, "w", 2, set()).name == "w.name"


def test_record_cables_the_record_then_the_params_then_the_scenario():
    with_cables, without = Rig(), Rig().replace(cables=False)
    assert manifest.record_cables({"cables": False}, "w", True, with_cables) is False      # its own wins
    assert manifest.record_cables({}, "w", False, with_cables) is False                    # then [params]
    assert manifest.record_cables({}, "w", None, without) is False                         # then the scenario
    assert manifest.record_cables({}, "w", None, with_cables) is True
    assert refusal(manifest.record_cables, {}, "w", None, None).name == "w.cables"
    assert refusal(manifest.record_cables, {"cables": "yes"}, "w", None, None).reason == \
        "must be true or false, got 'yes'"


def test_record_rig_takes_the_record_over_the_params_over_the_scenario_and_lists_what_is_missing():
    base = manifest.scenario_rig("tang2021-steel", Path("."), "m.toml", True)
    rig = manifest.record_rig({"params": {"mp": 0.03}}, "w", {"mp": 0.02, "k": 1000.0}, True, base)
    assert (rig.mp, rig.k, rig.EI) == (0.03, 1000.0, STEEL_EI)
    err = refusal(manifest.record_rig, {"params": {"EI": 0.2}}, "w", {"rho": 0.164}, True, None)
    assert err.name == "w.params.L" and "(missing: L, mp, Jp, D, k)" in err.reason
    # without cables neither D nor k is needed
    err = refusal(manifest.record_rig, {"params": {"EI": 0.2}}, "w", {"rho": 0.164}, False, None)
    assert "(missing: L, mp, Jp)" in err.reason
    assert refusal(manifest.record_rig, {"params": {"EI": -1}}, "w", {}, True, base).name == "w.params.EI"


def test_record_material_is_one_of_the_library():
    assert manifest.record_material({"material": "copper"}, "w") == "copper"
    assert manifest.record_material({}, "w") is None
    assert refusal(manifest.record_material, {"material": "gold"}, "w").name == "w.material"


def test_parse_record_needs_exactly_one_of_file_or_list_and_keeps_file_keys_off_a_list(tmp_path):
    ctx = manifest.ManifestContext("m.toml", tmp_path, True, True, 0.5, {}, None, Rig())
    rec = manifest.parse_record({"frequencies_hz": [2.0, 8.0]}, 2, ctx, set())
    assert (rec.name, rec.index, rec.frequencies_hz, rec.frequencies_se_hz) == ("record-2", 2, (2.0, 8.0),
                                                                                (0.01, 0.04))   # 0.5 % of each
    assert refusal(manifest.parse_record, {}, 1, ctx, set()).reason == "needs exactly one of file or frequencies_hz"
    both = {"file": "a.csv", "frequencies_hz": [2.0]}
    assert refusal(manifest.parse_record, both, 1, ctx, set()).reason == "needs exactly one of file or frequencies_hz"
    err = refusal(manifest.parse_record, {"frequencies_hz": [2.0], "fmax": 9.0}, 1, ctx, set())
    assert err.name == "m.toml:record[1].fmax"


def test_file_record_reads_its_window_and_refuses_a_record_shorter_than_two_cycles(tmp_path):
    fs, f = 200.0, 2.5
    t = np.arange(2000) / fs                                 # 10 s
    np.savetxt(tmp_path / "a.csv", np.column_stack([t, 1e-3 * np.sin(2 * np.pi * f * t)]), delimiter=",",
               header="time_s,tip_m", comments="")
    ctx = manifest.ManifestContext("m.toml", tmp_path, True, True, 0.5, {}, None, Rig())
    rec = manifest.file_record({"file": "a.csv", "t_start": 1.0, "fmax": 50.0}, "w", "a", Rig(), None, 1, ctx)
    assert rec.time_s.size == 2000 and (rec.t_start, rec.fmax) == (1.0, 50.0)
    assert abs(rec.time_base.step_s - 1 / fs) < 1e-12
    f1 = 2.7242                                              # Table 2, steel with cables: two cycles are 0.73 s
    err = refusal(manifest.file_record, {"file": "a.csv", "t_start": 9.5}, "w", "a", Rig(), None, 1, ctx)
    assert err.name == "a.csv" and "shorter than two cycles" in err.reason and 0.5 < 2 / f1 < 0.8
    assert refusal(manifest.file_record, {"file": "../a.csv"}, "w", "a", Rig(), None, 1, ctx).name == "w.file"


def test_manifest_floor_is_checked_under_its_key():
    assert manifest.manifest_floor({}, "m.toml") is None
    assert manifest.manifest_floor({"model_floor_pct": 0.2}, "m.toml") == 0.2
    assert refusal(manifest.manifest_floor, {"model_floor_pct": 100}, "m.toml").name == "m.toml:model_floor_pct"
    assert refusal(manifest.manifest_floor, {"model_floor_pct": "x"}, "m.toml").name == "m.toml:model_floor_pct"


# ------------------------------------------------------------------ the LabVIEW file's steps, one at a time

HEADER = ["LabVIEW Measurement\t", "Writer_Version\t2", "Separator\tComma", "Decimal_Separator\t.",
          "X_Columns\tMulti", "***End_of_Header***\t", ""]
SEGMENT = ["Channels,2", "Samples,4,4", "X0,0.5,0.25", "Delta_X,0.01,0.02", "***End_of_Header***,"]


def test_lvm_file_header_reads_the_separators_and_the_x_columns():
    layout, after = lvm.lvm_file_header(HEADER, "a.lvm")
    assert layout == lvm.LvmLayout(",", ".", "multi") and after == 6
    plain, _ = lvm.lvm_file_header(["LabVIEW Measurement", "Decimal_Separator\t,", "***End_of_Header***"], "a.lvm")
    assert plain == lvm.LvmLayout("\t", ",", "one")                       # the defaults: Tab, X_Columns One
    assert refusal(lvm.lvm_file_header, ["LabVIEW Measurement", "Separator\tTab"], "a.lvm").reason == \
        "file header has no ***End_of_Header***"


def test_lvm_segment_header_keeps_each_entry_and_its_first_line():
    seg, first_line, after = lvm.lvm_segment_header(HEADER + SEGMENT, 6, ",", "a.lvm")
    assert seg["Delta_X"] == ["0.01", "0.02"] and seg["X0"] == ["0.5", "0.25"]
    assert first_line == 8 and after == 12                                 # file lines are 1-based
    assert refusal(lvm.lvm_segment_header, HEADER + SEGMENT[:3], 6, ",", "a.lvm").reason.startswith(
        "has no segment header")


def test_lvm_column_names_skip_blank_lines():
    assert lvm.lvm_column_names(["", "  ", "X_Value,a,X_Value,tip_m"], 0, ",", "a.lvm") == \
        (["X_Value", "a", "X_Value", "tip_m"], 2)
    assert refusal(lvm.lvm_column_names, ["", ""], 0, ",", "a.lvm").reason == "has no data after its headers"


def test_lvm_channel_prefers_tip_m_and_its_own_x_value():
    names = ["X_Value", "a", "X_Value", "tip_m", "Comment"]
    assert lvm.lvm_channel(names, "multi", "a.lvm:9", "") == lvm.LvmChannel(signal=3, time=2, has_x=True)
    assert lvm.lvm_channel(["X_Value", "a", "b"], "one", "a.lvm:9", "") == lvm.LvmChannel(1, 0, True)
    # X_Columns Multi: a channel is a column right after an X_Value (a tip_m column without its own is not one)
    assert lvm.lvm_channel(["X_Value", "a", "tip_m"], "multi", "a.lvm:9", "") == lvm.LvmChannel(1, 0, True)
    assert lvm.lvm_channel(["X_Value", "a", "tip_m"], "one", "a.lvm:9", "") == lvm.LvmChannel(2, 0, True)
    assert lvm.lvm_channel(["a", "b"], "no", "a.lvm:9", "") == lvm.LvmChannel(0, None, False)
    err = refusal(lvm.lvm_channel, ["a", "b"], "one", "a.lvm:9", "a,b")
    assert err.name == "a.lvm:9" and err.reason.startswith("expected the column names")
    assert refusal(lvm.lvm_channel, ["X_Value", "Comment"], "one", "a.lvm:9", "").reason == "has no channel column"


def test_lvm_number_reads_a_decimal_comma_and_names_a_bad_cell():
    assert lvm.lvm_number(" 1,25 ", "w", ",") == 1.25
    assert refusal(lvm.lvm_number, "1.2.3", "a.lvm:12: tip_m", ".").name == "a.lvm:12: tip_m"
    assert "NaN or infinite" in refusal(lvm.lvm_number, "nan", "w", ".").reason


def test_lvm_samples_stop_at_a_second_segment_and_keep_their_lines():
    lines = ["X_Value;tip_m", "0,0;1,5", "", "0,1;-2", "0,2;3", "Channels;1", "9;9"]
    layout = lvm.LvmLayout(";", ",", "one")
    y, t_read, data_lines = lvm.lvm_samples(lines, 1, layout, lvm.LvmChannel(1, 0, True), ["X_Value", "tip_m"],
                                            "a.lvm")
    assert y.tolist() == [1.5, -2.0, 3.0] and t_read == [0.0, 0.1, 0.2] and data_lines == [2, 4, 5]
    err = refusal(lvm.lvm_samples, ["X_Value;tip_m", "0,0"], 1, layout, lvm.LvmChannel(1, 0, True),
                  ["X_Value", "tip_m"], "a.lvm")
    assert err.name == "a.lvm:2" and err.reason == "has 1 columns, the column names have 2"


def test_lvm_time_from_x_value_or_from_x0_and_delta_x_of_the_channel():
    seg = {"X0": ["0.5", "0.25"], "Delta_X": ["0.01", "0.02"]}
    read = lvm.lvm_time(3, [1.0, 2.0, 3.0], seg, lvm.LvmChannel(1, 0, True), ".", "a.lvm", 8)
    assert read.tolist() == [1.0, 2.0, 3.0]
    # the second channel (column 3 after its X_Value) takes the segment header's second entries
    t = lvm.lvm_time(4, [], seg, lvm.LvmChannel(2, None, True), ".", "a.lvm", 8)
    np.testing.assert_allclose(t, [0.25, 0.27, 0.29, 0.31], rtol=0, atol=1e-15)
    err = refusal(lvm.lvm_time, 4, [], {"X0": ["0"]}, lvm.LvmChannel(0, None, False), ".", "a.lvm", 8)
    assert err.name == "a.lvm:8" and err.reason.startswith("segment header has no Delta_X")
    err = refusal(lvm.lvm_time, 4, [], {"Delta_X": ["0"]}, lvm.LvmChannel(0, None, False), ".", "a.lvm", 8)
    assert err.name == "a.lvm: Delta_X"


def test_lvm_file_raw_reads_each_of_the_three_forms():
    body = [f"{0.01 * i:.2f},{math.sin(i):.6f}" for i in range(20)]
    full = lvm.lvm_file_raw("\n".join(HEADER + SEGMENT + ["X_Value,tip_m"] + body), "a.lvm", "w", None, None)
    assert full.notes["format"] == "LabVIEW measurement" and full.y.size == 20 and full.lines[0] == 14
    header_only = "\n".join(HEADER[:6] + ["time_s,tip_m"] + body)
    cols = lvm.lvm_file_raw(header_only, "a.lvm", "w", None, None)
    assert cols.notes["format"] == "LabVIEW text with its file header only, read as columns" and cols.lines[0] == 8
    bare = lvm.lvm_file_raw("\n".join(["time_s,tip_m"] + body), "a.lvm", "w", None, None)
    assert bare.notes["format"] == "LabVIEW text without its header block, read as columns"
    err = refusal(lvm.lvm_file_raw, "\n".join(HEADER + SEGMENT + ["X_Value,tip_m"] + body), "a.lvm", "w", 0, None)
    assert err.name == "w.time_column"


# ------------------------------------------------------------------ the time axis's steps

def _raw(t, lines=None) -> RawRecord:
    t = np.asarray(t, float)
    return RawRecord(t, np.sin(t), lines, "time_s", None)


def test_time_unit_of_the_record_then_the_header_then_seconds():
    raw = _raw(np.arange(10))
    assert clock.time_unit_of(raw, "ms", "w") == ("ms", "time_unit")
    raw.header_unit = "us"
    assert clock.time_unit_of(raw, None, "w") == ("us", "header")
    assert clock.time_unit_of(_raw(np.arange(10)), None, "w") == ("s", "default (seconds)")
    assert refusal(clock.time_unit_of, raw, "h", "w").name == "w.time_unit"


def test_checked_time_axis_names_the_line_of_a_reversal_and_converts_the_unit():
    stamps = np.arange(100) * 5.0                             # 5 ms steps: 200 Hz
    axis = clock.checked_time_axis(_raw(stamps), "ms", "a.csv", "w")
    assert abs(axis.fs_median_hz - 200.0) < 1e-9 and abs(axis.time_base.step_s - 0.005) < 1e-15
    back = stamps.copy()
    back[40] = back[38]
    err = refusal(clock.checked_time_axis, _raw(back, list(range(2, 102))), "ms", "a.csv", "w")
    assert err.name == "a.csv:42" and err.reason == "time_s is not increasing"    # sample 40's line is 42
    assert refusal(clock.checked_time_axis, _raw(np.arange(7)), "s", "a.csv", "w").reason == \
        "has 7 samples, too few for a record"
    rate = refusal(clock.checked_time_axis, _raw(stamps), "s", "a.csv", "w")      # 0.2 Hz in seconds
    assert rate.name == "w.time_unit" and rate.reason.endswith("ms gives 200 Hz, us gives 2e+05 Hz, ns gives 2e+08 Hz "
                                                               "(ms or us gives a plausible rate)")
