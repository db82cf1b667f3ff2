"""The bound module's surface: its stub (_handsynth.pyi, installed beside it) against the built
module, the docstrings of every public callable, and the defaults: the bindings', the Python
wrappers' and the command line's all equal the C++ option structs' (defaults())."""

import ast
import inspect
import json
import os

import numpy as np
import pytest

import handsynth
import handsynth.readers
import handsynth.torch
from handsynth import _handsynth

STUB = os.path.join(os.path.dirname(_handsynth.__file__), "_handsynth.pyi")

# The callables defaults() describes.
BOUND = {
    "Synthesizer": _handsynth.Synthesizer.__init__,
    "Synthesizer.meshes": _handsynth.Synthesizer.meshes,
    "Synthesizer.render": _handsynth.Synthesizer.render,
    "sample": _handsynth.sample,
    "profile_info": _handsynth.profile_info,
}
# render's arguments whose default is None, "not given" (the binding checks which apply to
# fixed or sampled cameras): defaults() holds what None stands for.
NOT_GIVEN = {"cameras", "camera_setup", "fit", "min_pixels", "camera_seed", "sensor"}


def _public(obj):
    return [name for name in dir(obj) if not name.startswith("_")]


def _signature(function):
    """[(name, default or inspect.Parameter.empty)] of a pybind11 function, from the signature
    line pybind11 puts first in its docstring (self left out)."""
    line = function.__doc__.splitlines()[0]
    tree = ast.parse(f"def {line}: pass").body[0]
    return _arguments(tree)


def _arguments(tree):
    args = tree.args.args
    defaults = [inspect.Parameter.empty] * (len(args) - len(tree.args.defaults)) + [
        ast.literal_eval(d) for d in tree.args.defaults]
    return [(a.arg, d) for a, d in zip(args, defaults) if a.arg != "self"]


def _stub():
    with open(STUB, encoding="utf-8") as f:
        return ast.parse(f.read())


def test_the_stub_and_py_typed_are_beside_the_module():
    assert os.path.isfile(STUB)
    assert os.path.isfile(os.path.join(os.path.dirname(_handsynth.__file__), "py.typed"))


def test_the_stub_names_every_public_attribute_with_the_modules_arguments_and_defaults():
    tree = _stub()
    functions = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    variables = {n.target.id for n in tree.body if isinstance(n, ast.AnnAssign)}
    stubbed = set(functions) | set(classes) | variables
    missing = sorted(set(_public(_handsynth)) - stubbed)
    assert not missing, f"{STUB}: no entry for {missing}"
    absent = sorted(name for name in stubbed if not hasattr(_handsynth, name))
    assert not absent, f"{STUB}: {absent} are not in the module"
    for name, node in functions.items():
        assert _arguments(node) == _signature(getattr(_handsynth, name)), name
    for name, node in classes.items():
        cls = getattr(_handsynth, name)
        members = {m.name: m for m in node.body if isinstance(m, ast.FunctionDef)}
        if issubclass(cls, BaseException):
            continue
        missing = sorted(set(_public(cls)) - set(members))
        assert not missing, f"{STUB}: {name} has no entry for {missing}"
        for member, m in members.items():
            bound = inspect.getattr_static(cls, member)
            if any(isinstance(d, ast.Name) and d.id == "property" for d in m.decorator_list):
                assert isinstance(bound, property), f"{name}.{member} is not a property"
            else:
                assert _arguments(m) == _signature(getattr(cls, member)), f"{name}.{member}"


def _bound_callables():
    for name in _public(_handsynth):
        obj = getattr(_handsynth, name)
        if callable(obj) and not isinstance(obj, type):
            yield name, obj
    for name in ["__init__"] + _public(_handsynth.Synthesizer):
        obj = getattr(_handsynth.Synthesizer, name)
        if not isinstance(inspect.getattr_static(_handsynth.Synthesizer, name), property):
            yield f"Synthesizer.{name}", obj


def test_every_bound_function_documents_itself_and_every_argument():
    for name, function in _bound_callables():
        lines = function.__doc__.splitlines()
        text = "\n".join(lines[1:]).strip()  # after pybind11's signature line
        assert text, f"{name}: no docstring beyond the signature"
        args = [arg for arg, _ in _signature(function)]
        if args:
            section = text.split("Args:", 1)
            assert len(section) == 2, f"{name}: no Args: section"
            for arg in args:
                assert f"\n    {arg}: " in "\n" + section[1], f"{name}: argument {arg} undocumented"
    for cls in (_handsynth.Synthesizer, _handsynth.Error):
        assert (cls.__doc__ or "").strip(), cls.__name__
    for name in _public(_handsynth.Synthesizer):
        member = inspect.getattr_static(_handsynth.Synthesizer, name)
        if isinstance(member, property):
            assert (member.__doc__ or "").strip(), f"Synthesizer.{name}"


def _package_members():
    for module in (handsynth, handsynth.readers, handsynth.torch):
        for name in _public(module):
            obj = getattr(module, name)
            if callable(obj):
                yield f"{module.__name__}.{name}", obj
            if isinstance(obj, type) and obj.__module__.startswith("handsynth"):
                for member, value in vars(obj).items():
                    if not member.startswith("_") and (callable(value) or
                                                       isinstance(value, property)):
                        yield f"{module.__name__}.{name}.{member}", value


def test_every_public_callable_of_the_package_has_a_docstring():
    undocumented = [name for name, obj in _package_members() if not (obj.__doc__ or "").strip()]
    assert not undocumented


def test_the_python_wrappers_document_every_argument():
    undocumented = []
    for name, obj in _package_members():
        function = obj.__init__ if isinstance(obj, type) else obj
        if not inspect.isfunction(function) or not function.__module__.startswith("handsynth"):
            continue
        doc = obj.__doc__ if isinstance(obj, type) else function.__doc__
        for parameter in inspect.signature(function).parameters:
            if parameter in ("self", "options"):
                continue
            if parameter not in doc:
                undocumented.append(f"{name}({parameter})")
    assert not undocumented


def test_the_bound_signatures_defaults_are_the_option_structs():
    defaults = _handsynth.defaults()
    assert set(defaults) == set(BOUND)
    for key, function in BOUND.items():
        given = {arg: d for arg, d in _signature(function) if d is not inspect.Parameter.empty}
        assert set(given) == set(defaults[key]), key
        for arg, value in given.items():
            if key == "Synthesizer.render" and arg in NOT_GIVEN:
                assert value is None, arg
                continue
            expected = defaults[key][arg]
            assert (value, type(value)) == (expected, type(expected)), f"{key}: {arg}"


def test_render_s_none_arguments_stand_for_the_structs_defaults():
    r = _handsynth.defaults()["Synthesizer.render"]
    synth = handsynth.Synthesizer(tess=4, backend="tbb")
    pose = handsynth.sample(1, seed=3)["poses"]
    fixed = synth.render(pose, height=24, width=24)
    explicit = synth.render(pose, cameras=r["cameras"], height=24, width=24)
    assert fixed["camera_names"] == explicit["camera_names"]
    assert fixed["depth"].tobytes() == explicit["depth"].tobytes()
    sampled = synth.render(pose, views=2, height=24, width=24)
    explicit = synth.render(pose, views=2, height=24, width=24, camera_setup=r["camera_setup"],
                            fit=r["fit"], min_pixels=r["min_pixels"], camera_seed=r["camera_seed"])
    assert sampled["extrinsics"].tobytes() == explicit["extrinsics"].tobytes()
    assert sampled["depth"].tobytes() == explicit["depth"].tobytes()
    # The size: none given is the struct's.
    assert handsynth._size(None, None, None) == (r["height"], r["width"])


def test_the_python_layer_takes_its_defaults_from_the_bindings():
    d = _handsynth.defaults()

    def wrapper(function):
        return {name: p.default for name, p in inspect.signature(function).parameters.items()
                if p.default is not inspect.Parameter.empty}

    assert wrapper(handsynth.Synthesizer.__init__) == d["Synthesizer"]
    assert wrapper(handsynth.Synthesizer.meshes) == d["Synthesizer.meshes"]
    render = wrapper(handsynth.Synthesizer.render)
    bound = dict(_signature(_handsynth.Synthesizer.render))
    for name in set(render) - {"size", "height", "width"}:
        assert render[name] == bound[name], name
    sample = wrapper(handsynth.sample)
    assert sample == {k: d["sample"][k] for k in ("mode", "seed", "first")}
    assert wrapper(handsynth.profile)["name"] == d["profile_info"]["name"]
    assert wrapper(handsynth.rest_pose)["name"] == d["profile_info"]["name"]
    assert wrapper(handsynth.draw_keypoints)["joint_order"] == d["Synthesizer"]["joint_order"]
    dataset = wrapper(handsynth.torch.SynthesizedDataset.__init__)
    assert (dataset["seed"], dataset["mode"]) == (d["sample"]["seed"], d["sample"]["mode"])
    sequence = handsynth.torch.SynthesizedDataset(1, mode="sequence", render={"size": 8})
    assert sequence.frames == d["sample"]["frames"]
    fixed = handsynth.torch.SynthesizedDataset(1, render={"size": 8})
    assert fixed.views_per_pose == _handsynth.camera_count(d["Synthesizer.render"]["cameras"])


@pytest.mark.parametrize("mode", ["prior", "sequence"])
def test_the_sampler_defaults_are_the_command_lines(cli, tmp_path, mode):
    # `handsynth sample` records the settings it drew with: its own defaults, independently of
    # the binding.
    count = 30 if mode == "sequence" else 2
    cli("sample", "--mode", mode, "--count", count, "--out", tmp_path / "s.csv", "--quiet")
    with open(tmp_path / "s.csv.json", encoding="utf-8") as f:
        record = json.load(f)
    d = _handsynth.defaults()["sample"]
    assert record["profile"] == d["profile"]
    # (weights: the record holds the resolved ones, every gesture's share)
    compared = [k for k in record["sampler"] if k in d and k not in ("mode", "weights")]
    assert len(compared) >= 7
    for key in compared:
        assert record["sampler"][key] == d[key], key


def test_error_is_a_value_error_with_the_python_wording():
    assert handsynth.Error is _handsynth.Error and issubclass(handsynth.Error, ValueError)
    with pytest.raises(handsynth.Error, match=r"^sampler: rotation_deg= must") as e:
        handsynth.sample(1, rotation_deg=500)
    assert "--" not in str(e.value)
    np.testing.assert_equal(_handsynth.python_wording("--rotation and --views"),
                            "rotation_deg= and views=")
