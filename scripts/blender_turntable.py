# blender_turntable.py: the Blender fixture of tests/cli/blender.sh (docs/import.md): an RGB-D
# turntable and an off-circle camera path with its truth frames, rendered by Blender itself.
#
#   blender -b --factory-startup --python scripts/blender_turntable.py -- OUT
#   blender -b --factory-startup --python scripts/blender_turntable.py -- OUT --path CAMS.json
#
# The second form renders only the truth frames of the cameras in CAMS.json (a transforms.json,
# e.g. from `ldir path P.path --to transforms --dataset DS` with DS imported from OUT/turntable:
# the same walk in Blender) into OUT/path/truth/NNNN.exr.
#
# writes (OUT is made; Blender world, Z up):
#   OUT/turntable/transforms.json  24 views on a circle (radius 3, height 0.6, looking level at
#                                  the axis), camera_angle_x, w, h; file_path rgb/NNNN (PNG,
#                                  sRGB, RGBA, no extension as in the NeRF synthetic sets),
#                                  depth_file_path depth/NNNN.exr (Cycles' Z pass)
#   OUT/path/cams.json             8 cameras off the circle (radius 3.6, heights 0.45 to 0.8,
#                                  looking down at (0, 0, 0.55)), transforms.json form
#   OUT/path/truth/NNNN.exr        Blender's own frames of those cameras: R, G, B, A (linear,
#                                  from the render's EXR), Z (planar depth)
# Blender 3.4 (Debian's), Cycles on the CPU, Diffuse BSDF materials only (shading does not depend
# on the view), direct light from two suns, the Standard view transform, a pixel filter of
# 0.01 px (each pixel is its centre's ray, like ldir's scanner). Cycles' Z pass is planar (depth
# along the optical axis): a camera facing a plane at distance 5 with a 90-degree fov gets 5.0
# in the centre and in the corner pixel (radial would be 8.2 there); this script checks that
# again on every run and stops if it ever is not. oiiotool (openimageio-tools) merges the truth
# frames' channels.
import json
import math
import os
import shutil
import subprocess
import sys

import bpy
from mathutils import Vector

W, H, FOV_DEG = 96, 72, 40.0
N_VIEWS, RADIUS, HEIGHT = 24, 3.0, 0.6
N_PATH = 8


def reset():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.engine = 'CYCLES'
    sc.cycles.device = 'CPU'
    sc.cycles.samples = 16
    sc.cycles.use_denoising = False
    sc.cycles.max_bounces = 0       # direct light only: diffuse shading, no noise from bounces
    sc.cycles.filter_width = 0.01   # point sampling at the pixel centre
    sc.cycles.seed = 1
    sc.render.resolution_x, sc.render.resolution_y = W, H
    sc.render.resolution_percentage = 100
    sc.render.film_transparent = True
    sc.view_settings.view_transform = 'Standard'
    sc.view_settings.look = 'None'
    sc.view_settings.exposure = 0
    sc.view_settings.gamma = 1
    sc.display_settings.display_device = 'sRGB'
    sc.view_layers[0].use_pass_z = True
    world = bpy.data.worlds.new("black")
    world.color = (0, 0, 0)
    sc.world = world
    return sc


def diffuse(name, c1, c2, scale):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    nt.nodes.clear()
    out = nt.nodes.new('ShaderNodeOutputMaterial')
    bsdf = nt.nodes.new('ShaderNodeBsdfDiffuse')
    chk = nt.nodes.new('ShaderNodeTexChecker')
    tc = nt.nodes.new('ShaderNodeTexCoord')
    chk.inputs['Color1'].default_value = (*c1, 1)
    chk.inputs['Color2'].default_value = (*c2, 1)
    chk.inputs['Scale'].default_value = scale
    nt.links.new(tc.outputs['Object'], chk.inputs['Vector'])
    nt.links.new(chk.outputs['Color'], bsdf.inputs['Color'])
    nt.links.new(bsdf.outputs['BSDF'], out.inputs['Surface'])
    return m


def add(obj, mat):
    obj.data.materials.append(mat)
    return obj


def build_scene(sc):
    bpy.ops.mesh.primitive_cube_add(size=0.8, location=(0, 0, 0.4))
    add(bpy.context.object, diffuse("box", (0.7, 0.25, 0.2), (0.2, 0.5, 0.7), 4.0))
    bpy.ops.mesh.primitive_uv_sphere_add(radius=0.3, location=(0, 0, 1.1), segments=64, ring_count=32)
    bpy.ops.object.shade_smooth()
    add(bpy.context.object, diffuse("ball", (0.75, 0.7, 0.2), (0.3, 0.3, 0.3), 6.0))
    bpy.ops.mesh.primitive_cylinder_add(radius=0.1, depth=1.2, location=(0.6, 0.35, 0.6), vertices=48)
    bpy.ops.object.shade_smooth()
    add(bpy.context.object, diffuse("rod", (0.2, 0.7, 0.3), (0.6, 0.6, 0.6), 8.0))
    for name, energy, rot in (("key", 2.5, (0.9, 0.3, 0.6)), ("fill", 0.8, (2.0, -0.4, 3.6))):
        light = bpy.data.lights.new(name, 'SUN')
        light.energy = energy
        light.angle = 0.0
        obj = bpy.data.objects.new(name, light)
        obj.rotation_euler = rot
        sc.collection.objects.link(obj)


def camera(sc, loc, target):
    data = bpy.data.cameras.new("cam")
    data.sensor_fit = 'HORIZONTAL'
    data.angle = math.radians(FOV_DEG)
    obj = bpy.data.objects.new("cam", data)
    sc.collection.objects.link(obj)
    obj.location = loc
    obj.rotation_euler = (Vector(target) - Vector(loc)).to_track_quat('-Z', 'Y').to_euler()
    bpy.context.view_layer.update()
    sc.camera = obj
    return obj


def compositor(sc, folder):
    """Depth (and the linear colour) to EXRs in folder: depth_NNNN.exr, color_NNNN.exr."""
    sc.use_nodes = True
    nt = sc.node_tree
    nt.nodes.clear()
    rl = nt.nodes.new('CompositorNodeRLayers')
    comp = nt.nodes.new('CompositorNodeComposite')
    nt.links.new(rl.outputs['Image'], comp.inputs['Image'])
    fo = nt.nodes.new('CompositorNodeOutputFile')
    fo.base_path = folder
    fo.format.file_format = 'OPEN_EXR'
    fo.format.color_depth = '32'
    fo.format.exr_codec = 'ZIP'
    fo.file_slots[0].path = 'depth_'
    nt.links.new(rl.outputs['Depth'], fo.inputs[0])
    fo.file_slots.new('color_')
    nt.links.new(rl.outputs['Image'], fo.inputs[1])


def render(sc, frame, png):
    sc.frame_current = frame
    sc.render.image_settings.file_format = 'PNG'
    sc.render.image_settings.color_mode = 'RGBA'
    sc.render.image_settings.color_depth = '8'
    sc.render.filepath = png
    bpy.ops.render.render(write_still=True)


def rows(obj):
    return [list(r) for r in obj.matrix_world]


def check_planar_depth(tmp):
    sc = reset()
    bpy.ops.mesh.primitive_plane_add(size=100, location=(0, 0, -5))
    cam = camera(sc, (0, 0, 0), (0, 0, -1))
    cam.data.angle = math.radians(90)
    compositor(sc, tmp)
    render(sc, 1, os.path.join(tmp, "plane.png"))
    img = bpy.data.images.load(os.path.join(tmp, "depth_0001.exr"))
    px = list(img.pixels)
    ch = img.channels
    centre = px[((H // 2) * W + W // 2) * ch]
    corner = px[0]
    print("blender_turntable: Z pass centre %.4f corner %.4f (planar: both 5)" % (centre, corner))
    if abs(centre - 5) > 1e-3 or abs(corner - 5) > 1e-3:
        sys.exit("blender_turntable: Cycles' Z pass is not planar here; the fixture would be wrong")


def truth_frame(sc, tmp, frame, dst):
    """Render the scene's camera as frame number frame; R, G, B, A and Z merged into dst."""
    render(sc, frame, os.path.join(tmp, "p.png"))
    d, c = (os.path.join(tmp, "%s_%04d.exr" % (s, frame)) for s in ("depth", "color"))
    subprocess.run(["oiiotool", c, "--ch", "R,G,B,A", d, "--ch", "R", "--chappend",
                    "--chnames", "R,G,B,A,Z", "-o", dst], check=True)


def render_given_path(sc, out, tmp, cams_json):
    from mathutils import Matrix
    with open(cams_json) as f:
        cams = json.load(f)
    os.makedirs(os.path.join(out, "path", "truth"), exist_ok=True)
    compositor(sc, tmp)
    for k, fr in enumerate(cams["frames"]):
        w, h = fr.get("w", cams.get("w", W)), fr.get("h", cams.get("h", H))
        if (w, h) != (W, H):
            sys.exit("blender_turntable: %s frame %d is %dx%d, the fixture renders %dx%d" % (cams_json, k, w, h, W, H))
        cam = camera(sc, (0, 0, 0), (0, 0, -1))
        fx = fr.get("fl_x", cams.get("fl_x"))
        cam.data.angle = 2 * math.atan(0.5 * W / fx) if fx else cams["camera_angle_x"]
        cam.matrix_world = Matrix(fr["transform_matrix"])
        bpy.context.view_layer.update()
        truth_frame(sc, tmp, 200 + k, os.path.join(out, "path", "truth", "%04d.exr" % k))


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    out = os.path.abspath(args[0])
    tmp = os.path.join(out, "tmp")
    os.makedirs(tmp, exist_ok=True)
    check_planar_depth(tmp)
    if len(args) == 3 and args[1] == "--path":
        sc = reset()
        build_scene(sc)
        render_given_path(sc, out, tmp, os.path.abspath(args[2]))
        shutil.rmtree(tmp)
        return

    sc = reset()
    build_scene(sc)
    tt = os.path.join(out, "turntable")
    for sub in ("rgb", "depth"):
        os.makedirs(os.path.join(tt, sub), exist_ok=True)
    compositor(sc, tmp)
    frames = []
    for i in range(N_VIEWS):
        a = 2 * math.pi * i / N_VIEWS
        cam = camera(sc, (RADIUS * math.cos(a), RADIUS * math.sin(a), HEIGHT), (0, 0, HEIGHT))
        render(sc, i + 1, os.path.join(tt, "rgb", "%04d.png" % i))
        shutil.move(os.path.join(tmp, "depth_%04d.exr" % (i + 1)), os.path.join(tt, "depth", "%04d.exr" % i))
        frames.append({"file_path": "rgb/%04d" % i, "depth_file_path": "depth/%04d.exr" % i,
                       "transform_matrix": rows(cam)})
    with open(os.path.join(tt, "transforms.json"), "w") as f:
        json.dump({"camera_angle_x": math.radians(FOV_DEG), "w": W, "h": H, "frames": frames}, f, indent=1)

    path = os.path.join(out, "path")
    os.makedirs(os.path.join(path, "truth"), exist_ok=True)
    cams = []
    for k in range(N_PATH):
        a = math.radians(7 + 11 * k)
        z = 0.45 + 0.05 * k
        cam = camera(sc, (3.6 * math.cos(a), 3.6 * math.sin(a), z), (0, 0, 0.55))
        truth_frame(sc, tmp, 100 + k, os.path.join(path, "truth", "%04d.exr" % k))
        cams.append({"file_path": "truth/%04d" % k, "transform_matrix": rows(cam)})
    with open(os.path.join(path, "cams.json"), "w") as f:
        json.dump({"camera_angle_x": math.radians(FOV_DEG), "w": W, "h": H, "frames": cams}, f, indent=1)
    shutil.rmtree(tmp)


main()
