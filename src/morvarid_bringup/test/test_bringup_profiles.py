"""Pure tests of launch profiles: parsing, overrides, substitutions, parameter merging."""

from pathlib import Path

import pytest
import yaml

from morvarid_bringup.profiles import (
    ProfileError,
    apply_overrides,
    bind_arguments,
    load_profile,
    node_parameters,
    parse_profile,
    profiles_dir,
    substitute,
)

BASE = {
    "name": "t",
    "use_sim_time": True,
    "nodes": {
        "a": {"package": "morvarid_sim", "executable": "sim_hull_node", "set": {"x": 1}},
        "b": {"package": "morvarid_guidance", "executable": "mixer_node", "on_exit": "shutdown"},
    },
}


def test_parse_and_defaults():
    prof = parse_profile(BASE, "t.yaml")
    assert list(prof.nodes) == ["a", "b"]
    assert prof.nodes["a"].on_exit == "fail" and prof.nodes["a"].wait is True
    assert prof.nodes["b"].on_exit == "shutdown"


@pytest.mark.parametrize(
    "bad, reason",
    [
        ({"nodes": {}}, "non-empty"),
        ({"nodes": {"1x": {"package": "p", "executable": "e"}}}, "valid ROS node name"),
        ({"nodes": {"a": {"executable": "e"}}}, "'package' is required"),
        ({"nodes": {"a": {"package": "p", "executable": "e", "on_exit": "x"}}}, "on_exit"),
        ({"nodes": {"a": {"package": "p", "executable": "e", "typo": 1}}}, "unknown keys"),
        ([1, 2], "mapping"),
    ],
)
def test_bad_profiles_are_refused_with_a_reason(bad, reason):
    with pytest.raises(ProfileError, match=reason):
        parse_profile(bad, "bad.yaml")


def test_overrides():
    prof = parse_profile(BASE)
    out = apply_overrides(
        prof,
        sets=["a.speedup=10", "*.seed=7", "b.name=[1, 2.5]"],
        remaps=["a:x:=y"],
        without=[],
    )
    assert out.nodes["a"].set == {"x": 1, "speedup": 10, "seed": 7}
    assert out.nodes["b"].set == {"seed": 7, "name": [1, 2.5]}
    assert out.nodes["a"].remappings == {"x": "y"}
    assert prof.nodes["a"].set == {"x": 1}, "the original profile is not modified"
    assert list(apply_overrides(prof, without=["a"]).nodes) == ["b"]
    assert list(apply_overrides(prof, only=["a"]).nodes) == ["a"]
    for bad in (
        dict(sets=["a=1"]),
        dict(sets=["zz.p=1"]),
        dict(remaps=["a:x"]),
        dict(without=["zz"]),
    ):
        with pytest.raises(ProfileError):
            apply_overrides(prof, **bad)


def test_substitutions(monkeypatch, tmp_path):
    monkeypatch.setenv("MORVARID_T", "v")
    monkeypatch.delenv("MORVARID_UNSET", raising=False)
    assert substitute("$(run_dir)/dev/gnss", tmp_path) == f"{tmp_path}/dev/gnss"
    assert substitute({"k": ["$(env MORVARID_T)"]}, tmp_path) == {"k": ["v"]}
    assert substitute("$(env MORVARID_UNSET fallback)", tmp_path) == "fallback"
    assert substitute(3.5, tmp_path) == 3.5
    with pytest.raises(ProfileError, match="not set"):
        substitute("$(env MORVARID_UNSET)", tmp_path)
    assert Path(substitute("$(share morvarid_bringup)", tmp_path), "package.xml").exists()


def test_node_parameters_merge_files_then_overrides(tmp_path):
    f1 = tmp_path / "one.yaml"
    f1.write_text(
        yaml.safe_dump(
            {
                "/**": {"ros__parameters": {"p": 1, "q": 1}},
                "a": {"ros__parameters": {"q": 2, "r": "$(run_dir)"}},
                "other": {"ros__parameters": {"z": 9}},
            }
        )
    )
    data = dict(BASE)
    data["nodes"] = {
        "a": {"package": "p", "executable": "e", "parameters": [str(f1)], "set": {"r2": 3}}
    }
    prof = parse_profile(data)
    params = node_parameters(prof.nodes["a"], prof, tmp_path)
    assert params == {"p": 1, "q": 2, "r": str(tmp_path), "use_sim_time": True, "r2": 3}


def test_missing_parameter_file_is_named():
    data = {
        "nodes": {
            "a": {
                "package": "p",
                "executable": "e",
                "parameters": ["morvarid_sim/config/nope.yaml"],
            }
        }
    }
    prof = parse_profile(data)
    with pytest.raises(ProfileError, match="nope.yaml"):
        node_parameters(prof.nodes["a"], prof, Path("/tmp"))


def test_shipped_profiles_load_and_resolve(tmp_path):
    names = sorted(p.stem for p in profiles_dir().glob("*.yaml"))
    assert {"sim", "boat"} <= set(names)
    for name in names:
        prof = load_profile(name)
        prof = bind_arguments(prof, {a: str(tmp_path / a) for a in prof.arguments})
        for spec in prof.nodes.values():
            node_parameters(spec, prof, tmp_path)  # every parameter file exists and parses


def _cli_profile(tmp_path, argv):
    import argparse

    from morvarid_bringup.cli import build_parser, load_launch_profile

    args, extra = build_parser().parse_known_args(argv)
    assert isinstance(args, argparse.Namespace)
    return load_launch_profile(args, extra)


def test_profile_options_and_arguments(tmp_path):
    data = dict(BASE)
    data["arguments"] = ["bag"]
    data["nodes"] = {
        "a": {"package": "p", "executable": "e", "set": {"input": "$(arg bag)"}},
        "b": {"package": "p", "executable": "e"},
    }
    data["options"] = {
        "current": {
            "set": ["a.current_east", "a.current_north"],
            "split": ",",
            "type": "float",
            "help": "E,N m/s",
        },
        "guidance": {"set": ["b.algorithm"], "choices": ["los", "ilos"]},
        "seed": {"set": ["a.noise_seed", "b.seed"], "type": "int"},
    }
    path = tmp_path / "p.yaml"
    path.write_text(yaml.safe_dump(data))
    bag = tmp_path / "bag"
    bag.mkdir()
    prof = _cli_profile(
        tmp_path,
        [
            "launch",
            str(path),
            str(bag),
            "--current",
            "0.1,-0.2",
            "--guidance",
            "ilos",
            "--set",
            "b.x=1",
        ],
    )
    assert prof.nodes["a"].set == {
        "input": str(bag.resolve()),
        "current_east": 0.1,
        "current_north": -0.2,
    }
    assert prof.nodes["b"].set == {"algorithm": "ilos", "x": 1}
    seeded = _cli_profile(tmp_path, ["launch", str(path), str(bag), "--seed", "7"])
    assert seeded.nodes["a"].set["noise_seed"] == 7 and seeded.nodes["b"].set["seed"] == 7
    with pytest.raises(ProfileError, match="expected 2 value"):
        _cli_profile(tmp_path, ["launch", str(path), str(bag), "--current", "0.1"])
    with pytest.raises(ProfileError, match="choose from"):
        _cli_profile(tmp_path, ["launch", str(path), str(bag), "--guidance", "pid"])
    with pytest.raises(ProfileError, match="unknown option"):
        _cli_profile(tmp_path, ["launch", str(path), str(bag), "--bogus", "1"])
    with pytest.raises(ProfileError, match="not a float"):
        _cli_profile(tmp_path, ["launch", str(path), str(bag), "--current", "a,b"])
    with pytest.raises(ProfileError, match=r"NODE\.PARAM"):
        parse_profile({"nodes": BASE["nodes"], "options": {"x": {"set": ["zz.p"]}}})


def test_containers_group_nodes_and_isolate_undoes_them():
    import copy

    data = copy.deepcopy(BASE)
    data["nodes"]["c"] = {"package": "morvarid_guidance", "executable": "mixer_node"}
    # the profile default puts every node in "graph"; b opts out, c names another
    data["container"] = "graph"
    data["nodes"]["b"]["container"] = ""
    data["nodes"]["c"]["container"] = "other"
    prof = parse_profile(data, "t.yaml")
    assert prof.groups() == {"graph": ["a"], "b": ["b"], "other": ["c"]}
    assert prof.container_of("a") == "graph" and prof.container_of("b") == ""
    # a round trip through to_dict keeps the grouping
    assert parse_profile(prof.to_dict(), "again.yaml").groups() == prof.groups()
    iso = apply_overrides(prof, isolate=True)
    assert iso.groups() == {"a": ["a"], "b": ["b"], "c": ["c"]}
    assert prof.groups()["graph"] == ["a"]  # the original is untouched
    # without any container key every node is a process of its own
    assert parse_profile(BASE, "t.yaml").groups() == {"a": ["a"], "b": ["b"]}


@pytest.mark.parametrize(
    "container, reason", [("has-dash", "letters, digits"), ("a", "name of a node")]
)
def test_bad_container_names_are_refused(container, reason):
    data = dict(BASE, container=container)
    with pytest.raises(ProfileError, match=reason):
        parse_profile(data, "t.yaml")


def test_the_sim_profile_runs_in_one_container():
    prof = load_profile("sim")
    assert list(prof.groups()) == ["graph"]
    assert prof.groups()["graph"] == list(prof.nodes)


def test_only_the_sim_profile_labels_its_shore_link_telemetry_simulated(tmp_path):
    labels = {}
    for name in ("sim", "boat"):
        prof = load_profile(name)
        labels[name] = node_parameters(prof.nodes["shore_link"], prof, tmp_path)["simulated"]
    assert labels == {"sim": True, "boat": False}


@pytest.mark.parametrize("name", ["sim", "boat"])
def test_the_foxglove_node_starts_only_with_the_foxglove_option(tmp_path, name):
    plain = _cli_profile(tmp_path, ["launch", name])
    assert "foxglove" not in plain.nodes and "foxglove" in plain.optional
    bare = _cli_profile(tmp_path, ["launch", name, "--foxglove"])
    spec = bare.nodes["foxglove"]
    params = node_parameters(spec, bare, tmp_path)
    assert (spec.executable, spec.on_exit, bare.container_of("foxglove")) == (
        "foxglove_node", "restart", "")  # fmt: skip
    assert params["port"] == 8765 and params["address"] == "127.0.0.1"
    assert params["simulated"] is (name == "sim")  # simulated data says so
    given = _cli_profile(tmp_path, ["launch", name, "--foxglove", "9001", "--speedup", "2"]
                         if name == "sim" else ["launch", name, "--foxglove", "9001"])  # fmt: skip
    assert node_parameters(given.nodes["foxglove"], given, tmp_path)["port"] == 9001


def test_an_option_may_enable_only_an_optional_node():
    data = dict(BASE, nodes=dict(BASE["nodes"], c={"package": "p", "executable": "e",
                                                   "optional": True}))  # fmt: skip
    prof = parse_profile(dict(data, options={"c": {"set": ["c.port"], "enables": "c"}}))
    assert list(prof.nodes) == ["a", "b"] and list(prof.optional) == ["c"]
    assert list(apply_overrides(prof, ["c.port=1"], enable=["c"]).nodes) == ["a", "b", "c"]
    with pytest.raises(ProfileError, match="not an optional node"):
        parse_profile(dict(data, options={"x": {"set": ["a.p"], "enables": "a"}}))
    with pytest.raises(ProfileError, match="does not enable"):
        parse_profile(dict(data, options={"x": {"set": ["c.port"]}}))
    with pytest.raises(ProfileError, match="no optional node"):
        apply_overrides(prof, enable=["a"])


@pytest.mark.parametrize("tool", ["identify", "resim"])
def test_the_identification_tools_are_morvarid_subcommands(tool, capsys):
    from morvarid_bringup.cli import main

    with pytest.raises(SystemExit) as exc:
        main([tool, "--help"])
    assert exc.value.code == 0
    assert f"morvarid {tool}" in capsys.readouterr().out


def test_the_sim_profile_takes_an_identified_hull_file(tmp_path):
    prof = load_profile("sim")
    opt = prof.options["hull"]
    f = tmp_path / "hull.yaml"
    assert opt.to_sets(str(f)) == [f"sim_hull.hull={f}", f"ekf.hull={f}"]


def test_the_obstacle_option_gives_the_simulator_its_file_and_starts_the_tracker(tmp_path):
    plain = _cli_profile(tmp_path, ["launch", "sim"])
    assert "obstacles" not in plain.nodes and "obstacles" in plain.optional
    assert "obstacles_file" not in plain.nodes["sim_hull"].set
    prof = _cli_profile(tmp_path, ["launch", "sim", "--obstacles", "obstacles_demo.yaml"])
    assert prof.nodes["sim_hull"].set["obstacles_file"] == "obstacles_demo.yaml"
    spec = prof.nodes["obstacles"]
    assert (spec.package, spec.executable, spec.on_exit) == (
        "morvarid_obstacles", "obstacle_node", "restart")  # fmt: skip
    boat = _cli_profile(tmp_path, ["launch", "boat"])
    assert boat.nodes["obstacles"].executable == "obstacle_node"
