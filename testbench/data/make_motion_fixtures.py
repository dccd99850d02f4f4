#!/usr/bin/env python3
"""Writes the motion / animation / skin / morph fixtures of testbench/data:
anim/*.gltf (valid files the scene fixtures refer to) and the bad-input
files bad/anim_*.gltf, bad/skin_*.gltf, bad/morph_*.gltf and bad/scene_*.json
for shutter, lens, camera close, motion, deformers, glTF animation selection
and the new procedural types. Deterministic; rerun after editing.
Each bad file has exactly one problem; the expected message fragment is in
testbench/unit/test_scene_loader.cpp (SceneBadInput)."""
import base64
import copy
import json
import math
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))
BAD = os.path.join(HERE, "bad")
ANIM = os.path.join(HERE, "anim")


class Gltf:
    """A one-triangle glTF with helpers to append accessors to one buffer."""

    def __init__(self):
        self.bin = b""
        self.j = {
            "asset": {"version": "2.0", "generator": "stochz motion fixtures"},
            "scene": 0,
            "scenes": [{"nodes": [0]}],
            "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {}}]}],
            "accessors": [],
            "bufferViews": [],
        }
        pos = self.add("f", [0, 0, 0, 1, 0, 0, 0, 1, 0], "VEC3", 3)
        self.j["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = pos

    def add(self, fmt, values, type_, ncomp, normalized=False, count=None):
        ct = {"f": 5126, "B": 5121, "H": 5123, "b": 5120, "h": 5122, "I": 5125}[fmt]
        data = struct.pack("<%d%s" % (len(values), fmt), *values)
        while len(self.bin) % 4:
            self.bin += b"\0"
        view = {"buffer": 0, "byteOffset": len(self.bin), "byteLength": len(data)}
        self.bin += data
        self.j["bufferViews"].append(view)
        acc = {"bufferView": len(self.j["bufferViews"]) - 1, "componentType": ct,
               "count": count if count is not None else len(values) // ncomp, "type": type_}
        if normalized:
            acc["normalized"] = True
        self.j["accessors"].append(acc)
        return len(self.j["accessors"]) - 1

    def animate(self, node, path, times, values, interp="LINEAR", out_type="VEC3", out_fmt="f", ncomp=3,
                normalized=False):
        i = self.add("f", times, "SCALAR", 1)
        o = self.add(out_fmt, values, out_type, ncomp, normalized)
        anims = self.j.setdefault("animations", [{"channels": [], "samplers": []}])
        a = anims[0]
        a["samplers"].append({"input": i, "output": o, "interpolation": interp})
        a["channels"].append({"sampler": len(a["samplers"]) - 1, "target": {"node": node, "path": path}})
        return a

    def dump(self):
        j = copy.deepcopy(self.j)
        data = self.bin
        while len(data) % 4:
            data += b"\0"
        j["buffers"] = [{"byteLength": len(data),
                         "uri": "data:application/octet-stream;base64," + base64.b64encode(data).decode()}]
        return json.dumps(j, indent=1) + "\n"


def skinned():
    """Triangle skinned to two joints (nodes 1, 2) with identity bind matrices."""
    g = Gltf()
    g.j["nodes"] = [{"mesh": 0, "skin": 0}, {"children": [2]}, {"translation": [0, 1, 0]}]
    g.j["scenes"][0]["nodes"] = [0, 1]
    prim = g.j["meshes"][0]["primitives"][0]
    prim["attributes"]["JOINTS_0"] = g.add("H", [0, 1, 0, 0] * 3, "VEC4", 4)
    prim["attributes"]["WEIGHTS_0"] = g.add("f", [1, 0, 0, 0, 0.5, 0.5, 0, 0, 0, 1, 0, 0], "VEC4", 4)
    ident = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    g.j["skins"] = [{"joints": [1, 2], "inverseBindMatrices": g.add("f", ident * 2, "MAT4", 16)}]
    return g


def morphed(targets=2):
    g = Gltf()
    prim = g.j["meshes"][0]["primitives"][0]
    prim["targets"] = [{"POSITION": g.add("f", [0, 0, 0.1 * (t + 1)] * 3, "VEC3", 3)} for t in range(targets)]
    return g


def write(dirname, name, text):
    with open(os.path.join(dirname, name), "w") as f:
        f.write(text)


def bad_gltf():
    out = {}
    g = Gltf(); g.animate(0, "translation", [0, 1], [0, 0, 0, 1, 0, 0]); g.j["animations"][0]["samplers"][0]["interpolation"] = "SMOOTH"
    out["anim_bad_interpolation.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1, 1], [0, 0, 0, 1, 0, 0, 2, 0, 0])
    out["anim_times_not_increasing.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [-1, 1], [0, 0, 0, 1, 0, 0])
    out["anim_negative_time.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1], [0, 0, 0, 1, 0, 0])
    g.j["accessors"][g.j["animations"][0]["samplers"][0]["input"]]["type"] = "VEC2"
    g.j["accessors"][g.j["animations"][0]["samplers"][0]["input"]]["count"] = 1
    out["anim_input_not_scalar.gltf"] = g
    g = Gltf()
    i = g.add("H", [0, 1], "SCALAR", 1); o = g.add("f", [0, 0, 0, 1, 0, 0], "VEC3", 3)
    g.j["animations"] = [{"samplers": [{"input": i, "output": o}], "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]}]
    out["anim_input_not_float.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1, 2], [0, 0, 0, 1, 0, 0])
    out["anim_output_count.gltf"] = g
    g = Gltf(); g.animate(0, "rotation", [0, 1], [0, 0, 0, 0, 0, 1])
    out["anim_rotation_vec3.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1], [0, 0, 0, 100, 0, 0], out_fmt="h", normalized=True)
    out["anim_translation_short.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0], [0, 0, 0, 1, 0, 0, 0, 0, 0], interp="CUBICSPLINE")
    out["anim_cubicspline_one_key.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1], [0, 0, 0, float("nan"), 0, 0])
    out["anim_nan_output.gltf"] = g
    g = Gltf(); g.animate(0, "rotation", [0, 1], [0, 0, 0, 1, 0, 0, 0, 0], out_type="VEC4", ncomp=4)
    out["anim_zero_quaternion_key.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1], [0, 0, 0, 1, 0, 0]); g.animate(0, "translation", [0, 1], [0, 0, 0, 2, 0, 0])
    out["anim_duplicate_target.gltf"] = g
    g = Gltf(); g.animate(0, "weights", [0, 1], [0, 1], out_type="SCALAR", ncomp=1)
    out["anim_weights_without_targets.gltf"] = g
    g = morphed(2); g.animate(0, "weights", [0, 1], [0, 1], out_type="SCALAR", ncomp=1)
    out["anim_weights_output_count.gltf"] = g
    g = Gltf(); g.j["nodes"][0]["matrix"] = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    g.animate(0, "translation", [0, 1], [0, 0, 0, 1, 0, 0])
    out["anim_matrix_node.gltf"] = g
    g = Gltf(); g.animate(0, "position", [0, 1], [0, 0, 0, 1, 0, 0])
    out["anim_bad_path.gltf"] = g
    g = Gltf(); g.animate(0, "translation", [0, 1], [0, 0, 0, 1, 0, 0]); g.j["animations"][0]["channels"][0]["sampler"] = 3
    out["anim_sampler_out_of_range.gltf"] = g

    g = skinned(); prim = g.j["meshes"][0]["primitives"][0]
    prim["attributes"]["JOINTS_0"] = g.add("H", [0, 1, 0, 0, 0, 5, 0, 0, 0, 1, 0, 0], "VEC4", 4)
    out["skin_joint_out_of_range.gltf"] = g
    g = skinned(); ident = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]
    g.j["skins"][0]["inverseBindMatrices"] = g.add("f", ident, "MAT4", 16)
    out["skin_ibm_count.gltf"] = g
    g = skinned(); g.j["skins"][0]["inverseBindMatrices"] = g.add("f", [1, 0, 0, 0, 1, 0, 0, 0, 1] * 2, "MAT3", 9)
    out["skin_ibm_not_mat4.gltf"] = g
    g = skinned(); prim = g.j["meshes"][0]["primitives"][0]
    prim["attributes"]["WEIGHTS_0"] = g.add("f", [1, 0, 0, 0, 1.5, -0.5, 0, 0, 0, 1, 0, 0], "VEC4", 4)
    out["skin_weights_negative.gltf"] = g
    g = skinned(); prim = g.j["meshes"][0]["primitives"][0]
    prim["attributes"]["WEIGHTS_0"] = g.add("f", [1, 0, 0, 0, 0, 0, 0, 0, 0, 1, 0, 0], "VEC4", 4)
    out["skin_weights_zero.gltf"] = g
    g = skinned(); del g.j["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"]
    out["skin_missing_weights.gltf"] = g
    g = skinned(); prim = g.j["meshes"][0]["primitives"][0]
    prim["attributes"]["JOINTS_0"] = g.add("f", [0, 1, 0, 0] * 3, "VEC4", 4)
    out["skin_joints_float.gltf"] = g
    g = skinned(); prim = g.j["meshes"][0]["primitives"][0]
    del prim["attributes"]["JOINTS_0"]; del prim["attributes"]["WEIGHTS_0"]
    out["skin_no_joints_attribute.gltf"] = g
    g = skinned(); g.j["skins"][0]["joints"] = [1, 7]
    out["skin_joint_node_out_of_range.gltf"] = g
    g = skinned(); g.j["nodes"].append({"skin": 0}); g.j["scenes"][0]["nodes"].append(3)
    out["skin_without_mesh.gltf"] = g
    g = skinned(); prim = g.j["meshes"][0]["primitives"][0]
    prim["attributes"]["JOINTS_0"] = g.add("H", [0, 1, 0, 0] * 2, "VEC4", 4)
    out["skin_joints_count_mismatch.gltf"] = g
    g = skinned(); g.j["nodes"].append({"children": [2]}); g.j["scenes"][0]["nodes"].append(3)
    out["skin_joint_two_parents.gltf"] = g

    g = morphed(2); prim = g.j["meshes"][0]["primitives"][0]
    g.j["meshes"][0]["primitives"].append({"attributes": dict(prim["attributes"]), "targets": [prim["targets"][0]]})
    out["morph_target_count_mismatch.gltf"] = g
    g = morphed(1); g.j["meshes"][0]["primitives"][0]["targets"][0]["POSITION"] = g.add("f", [0, 0, 1] * 2, "VEC3", 3)
    out["morph_target_vertex_count.gltf"] = g
    g = morphed(2); g.j["meshes"][0]["weights"] = [0.5, 0.5, 0.5]
    out["morph_weights_length.gltf"] = g
    g = morphed(2); g.j["nodes"][0]["weights"] = [0.5]
    out["morph_node_weights_length.gltf"] = g
    for name, g in out.items():
        write(BAD, name, g.dump())


def good_gltf():
    # Translation 0 -> (2, 0, 0) over [0, 1] s (LINEAR), named "slide"; a
    # second animation "lift" moves y by STEP at t = 0.5.
    g = Gltf()
    g.animate(0, "translation", [0, 1], [0, 0, 0, 2, 0, 0])
    g.j["animations"][0]["name"] = "slide"
    i = g.add("f", [0, 0.5], "SCALAR", 1)
    o = g.add("f", [0, 0, 0, 0, 1, 0], "VEC3", 3)
    g.j["animations"].append({"name": "lift", "samplers": [{"input": i, "output": o, "interpolation": "STEP"}],
                              "channels": [{"sampler": 0, "target": {"node": 0, "path": "translation"}}]})
    write(ANIM, "slide.gltf", g.dump())


CAM = {"position": [0, 0, 5], "target": [0, 0, 0]}


def scene(objects, camera=CAM, **extra):
    d = {}
    d.update(extra)
    d["camera"] = camera
    d["objects"] = objects
    return json.dumps(d, indent=1) + "\n"


def bad_scenes():
    box = {"type": "box"}
    lens_cam = lambda lens: dict(CAM, lens=lens)
    s = {
        "scene_shutter_close_before_open.json": scene([box], shutter={"open": 1.0, "close": 0.5}),
        "scene_shutter_unknown_key.json": scene([box], shutter={"open": 0.0, "length": 0.5}),
        "scene_shutter_string.json": scene([box], shutter={"open": "0"}),
        "scene_lens_negative_aperture.json": scene([box], lens_cam({"aperture_radius": -0.1, "focus_distance": 5})),
        "scene_lens_focus_missing.json": scene([box], lens_cam({"aperture_radius": 0.1})),
        "scene_lens_focus_zero.json": scene([box], lens_cam({"aperture_radius": 0.1, "focus_distance": 0})),
        "scene_lens_f_number_without_focal_length.json": scene([box], lens_cam({"f_number": 2.8, "focus_distance": 5})),
        "scene_lens_both_forms.json": scene([box], lens_cam({"aperture_radius": 0.1, "f_number": 2.8, "focal_length": 0.05, "focus_distance": 5})),
        "scene_lens_f_number_zero.json": scene([box], lens_cam({"f_number": 0, "focal_length": 0.05, "focus_distance": 5})),
        "scene_lens_unknown_key.json": scene([box], lens_cam({"radius": 0.1, "focus_distance": 5})),
        "scene_lens_aspect_zero.json": scene([box], lens_cam({"aperture_radius": 0.1, "focus_distance": 5, "aspect": 0})),
        "scene_lens_focus_point_behind.json": scene([box], lens_cam({"aperture_radius": 0.1, "focus_point": [0, 0, 9]})),
        "scene_lens_focus_both.json": scene([box], lens_cam({"aperture_radius": 0.1, "focus_distance": 5, "focus_point": [0, 0, 0]})),
        "scene_camera_close_unknown_key.json": scene([box], dict(CAM, close={"position": [0, 0, 6], "fov": 1})),
        "scene_camera_close_target_is_position.json": scene([box], dict(CAM, close={"position": [0, 0, 0]})),
        "scene_camera_close_up_parallel.json": scene([box], dict(CAM, close={"up": [0, 0, 1]})),
        "scene_motion_unknown_key.json": scene([box, {"type": "sphere", "motion": {"translate": [1, 0, 0]}}]),
        "scene_motion_not_object.json": scene([box, {"type": "sphere", "motion": [1, 0, 0]}]),
        "scene_motion_transform_close_bad.json": scene([box, {"type": "sphere", "motion": {"transform_close": {"scale": 0}}}]),
        "scene_deform_bad_type.json": scene([{"type": "box", "motion": {"deform": {"type": "wobble", "angle_deg": 10}}}]),
        "scene_deform_missing_angle.json": scene([{"type": "box", "motion": {"deform": {"type": "twist"}}}]),
        "scene_deform_toward_equals_axis.json": scene([{"type": "box", "motion": {"deform": {"type": "bend", "angle_deg": 10, "axis": "y", "toward": "y"}}}]),
        "scene_deform_bend_too_far.json": scene([{"type": "box", "motion": {"deform": {"type": "bend", "angle_deg": 400}}}]),
        "scene_deform_flat_axis.json": scene([{"type": "plane", "motion": {"deform": {"type": "twist", "angle_deg": 10, "axis": "y"}}}]),
        "scene_deform_sphere_field.json": scene([{"type": "sphere_field", "motion": {"deform": {"type": "twist", "angle_deg": 10}}}]),
        "scene_deform_bad_axis.json": scene([{"type": "box", "motion": {"deform": {"type": "twist", "angle_deg": 10, "axis": "w"}}}]),
        "scene_gltf_animation_index.json": scene([{"gltf": "../anim/slide.gltf", "animation": 2}], shutter={"open": 0, "close": 1}),
        "scene_gltf_animation_name.json": scene([{"gltf": "../anim/slide.gltf", "animation": "walk"}], shutter={"open": 0, "close": 1}),
        "scene_gltf_animation_type.json": scene([{"gltf": "../anim/slide.gltf", "animation": 1.5}]),
        "scene_gltf_motion_unknown_key.json": scene([{"gltf": "../anim/slide.gltf", "motion": {"deform": {"type": "twist", "angle_deg": 1}}}]),
        "scene_gltf_bad_animation_file.json": scene([{"gltf": "anim_times_not_increasing.gltf"}]),
        "scene_chess_piece_unknown.json": scene([{"type": "chess_piece", "piece": "knight"}]),
        "scene_chess_piece_missing.json": scene([{"type": "chess_piece"}]),
        "scene_chess_piece_detail.json": scene([{"type": "chess_piece", "piece": "pawn", "detail": 0}]),
        "scene_lathe_profile_open.json": scene([{"type": "lathe", "profile": [[1, 0], [1, 1], [0, 1]]}]),
        "scene_lathe_profile_short.json": scene([{"type": "lathe", "profile": [[0, 0], [0, 1]]}]),
        "scene_lathe_profile_not_pairs.json": scene([{"type": "lathe", "profile": [[0, 0], [1, 0.5, 2], [0, 1]]}]),
        "scene_skinned_tube_bones.json": scene([{"type": "skinned_tube", "bones": 9}]),
        "scene_skinned_tube_pose_length.json": scene([{"type": "skinned_tube", "bones": 3, "pose": [10, 20]}]),
        "scene_skinned_tube_pose_close_length.json": scene([{"type": "skinned_tube", "bones": 2, "motion": {"pose_close": [10, 20, 30]}}]),
        "scene_skinned_tube_taper.json": scene([{"type": "skinned_tube", "taper": 1.0}]),
        "scene_pose_close_without_tube.json": scene([{"type": "box", "motion": {"pose_close": [10]}}]),
        "scene_sphere_field_speed_range.json": scene([{"type": "sphere_field", "motion": {"speed": [2, 1]}}]),
        "scene_sphere_field_static_fraction.json": scene([{"type": "sphere_field", "motion": {"speed": 1, "static_fraction": 1.5}}]),
        "scene_sphere_field_motion_no_speed.json": scene([{"type": "sphere_field", "motion": {"static_fraction": 0.5}}]),
        "scene_sphere_field_negative_speed.json": scene([{"type": "sphere_field", "motion": {"speed": -1}}]),
    }
    for name, text in s.items():
        write(BAD, name, text)


if __name__ == "__main__":
    good_gltf()
    bad_gltf()
    bad_scenes()
