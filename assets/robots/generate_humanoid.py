#!/usr/bin/env python3
"""Writes stancekit_humanoid.urdf: the project's own HRP-2-class humanoid (about 1.5 m, 58 kg,
32 actuated joints). Standard library only. Run from anywhere:

    python3 assets/robots/generate_humanoid.py

How the numbers were chosen (see assets/README.md): segment lengths and masses follow HRP-2's
published proportions (1.54 m, 58 kg); every inertia is that of the segment's box or cylinder
collision shape with uniform density, so the inertias are physically consistent by construction;
limits are typical of position-controlled humanoids of that class.
"""
import math
import pathlib

OUT = pathlib.Path(__file__).with_name("stancekit_humanoid.urdf")


def box_inertia(m, x, y, z):
    return (m * (y * y + z * z) / 12, m * (x * x + z * z) / 12, m * (x * x + y * y) / 12)


def cyl_inertia(m, r, length):
    side = m * (3 * r * r + length * length) / 12
    return (side, side, m * r * r / 2)


def fmt(v):
    return " ".join(f"{x:.6g}" for x in v)


links = []
joints = []


def link(name, mass, shape, size, com=(0, 0, 0), rgba="0.7 0.7 0.75 1"):
    """A link whose inertia is its shape's, centred at `com` in the link frame."""
    if shape == "box":
        ixx, iyy, izz = box_inertia(mass, *size)
        geom = f'<box size="{fmt(size)}"/>'
    else:
        r, length = size
        ixx, iyy, izz = cyl_inertia(mass, r, length)
        geom = f'<cylinder radius="{r:.6g}" length="{length:.6g}"/>'
    links.append(
        f"""  <link name="{name}">
    <inertial>
      <origin xyz="{fmt(com)}" rpy="0 0 0"/>
      <mass value="{mass:.6g}"/>
      <inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" izz="{izz:.6g}"/>
    </inertial>
    <visual><origin xyz="{fmt(com)}" rpy="0 0 0"/><geometry>{geom}</geometry>
      <material name="{name}_colour"><color rgba="{rgba}"/></material></visual>
    <collision><origin xyz="{fmt(com)}" rpy="0 0 0"/><geometry>{geom}</geometry></collision>
  </link>"""
    )


def frame_link(name):
    links.append(f'  <link name="{name}"/>')


def joint(name, kind, parent, child, xyz, axis=(0, 0, 1), lower=0.0, upper=0.0, effort=0.0, velocity=0.0):
    lim = ""
    if kind in ("revolute", "prismatic"):
        lim = f'\n    <limit lower="{lower:.6g}" upper="{upper:.6g}" effort="{effort:.6g}" velocity="{velocity:.6g}"/>'
    ax = f'\n    <axis xyz="{fmt(axis)}"/>' if kind != "fixed" else ""
    joints.append(
        f"""  <joint name="{name}" type="{kind}">
    <origin xyz="{fmt(xyz)}" rpy="0 0 0"/>
    <parent link="{parent}"/>
    <child link="{child}"/>{ax}{lim}
  </joint>"""
    )


d = math.radians
X, Y, Z = (1, 0, 0), (0, 1, 0), (0, 0, 1)

# Trunk. The base link is the pelvis; its origin is the hip centre height (0.76 m at q = 0 with
# straight legs standing on the soles).
link("pelvis", 9.0, "box", (0.22, 0.28, 0.12))
link("waist_link", 1.0, "cylinder", (0.06, 0.08), com=(0, 0, 0.04))
joint("waist_y", "revolute", "pelvis", "waist_link", (0, 0, 0.06), Z, d(-45), d(45), 120, 3.0)
link("chest", 12.0, "box", (0.24, 0.32, 0.36), com=(0, 0, 0.2))
joint("waist_p", "revolute", "waist_link", "chest", (0, 0, 0.08), Y, d(-5), d(60), 200, 3.0)
link("neck_link", 0.5, "cylinder", (0.03, 0.06), com=(0, 0, 0.03))
joint("neck_y", "revolute", "chest", "neck_link", (0, 0, 0.4), Z, d(-45), d(45), 20, 4.0)
link("head", 3.0, "box", (0.18, 0.16, 0.2), com=(0.01, 0, 0.1))
joint("neck_p", "revolute", "neck_link", "head", (0, 0, 0.06), Y, d(-30), d(45), 20, 4.0)

# Legs: hip yaw, roll, pitch; knee pitch; ankle pitch, roll. Thigh and shank 0.30 m, ankle
# height 0.10 m above the sole.
for side, sy in (("l", 1), ("r", -1)):
    link(f"{side}_hip_y_link", 0.8, "cylinder", (0.05, 0.06), com=(0, 0, -0.03))
    joint(f"{side}_hip_y", "revolute", "pelvis", f"{side}_hip_y_link", (0, sy * 0.09, -0.06), Z, d(-30) if sy > 0 else d(-45), d(45) if sy > 0 else d(30), 150, 4.0)
    link(f"{side}_hip_r_link", 0.8, "box", (0.08, 0.08, 0.06))
    joint(f"{side}_hip_r", "revolute", f"{side}_hip_y_link", f"{side}_hip_r_link", (0, 0, -0.06), X, d(-25) if sy > 0 else d(-35), d(35) if sy > 0 else d(25), 200, 4.0)
    link(f"{side}_thigh", 4.5, "cylinder", (0.06, 0.30), com=(0, 0, -0.15))
    joint(f"{side}_hip_p", "revolute", f"{side}_hip_r_link", f"{side}_thigh", (0, 0, 0), Y, d(-120), d(45), 250, 4.0)
    link(f"{side}_shank", 3.0, "cylinder", (0.05, 0.30), com=(0, 0, -0.15))
    joint(f"{side}_knee_p", "revolute", f"{side}_thigh", f"{side}_shank", (0, 0, -0.30), Y, d(0), d(150), 300, 5.0)
    link(f"{side}_ankle_p_link", 0.4, "box", (0.06, 0.06, 0.05))
    joint(f"{side}_ankle_p", "revolute", f"{side}_shank", f"{side}_ankle_p_link", (0, 0, -0.30), Y, d(-75), d(45), 200, 4.0)
    link(f"{side}_foot", 1.2, "box", (0.24, 0.14, 0.04), com=(0.02, 0, -0.08))
    joint(f"{side}_ankle_r", "revolute", f"{side}_ankle_p_link", f"{side}_foot", (0, 0, 0), X, d(-20), d(20), 150, 4.0)
    frame_link(f"{side}_sole")
    joint(f"{side}_sole_joint", "fixed", f"{side}_foot", f"{side}_sole", (0.02, 0, -0.10))

# Arms: shoulder pitch, roll, yaw; elbow pitch; wrist yaw, pitch, roll; a one-finger gripper.
for side, sy in (("l", 1), ("r", -1)):
    link(f"{side}_shoulder_p_link", 0.5, "cylinder", (0.045, 0.06))
    joint(f"{side}_shoulder_p", "revolute", "chest", f"{side}_shoulder_p_link", (0, sy * 0.21, 0.3), Y, d(-180), d(60), 80, 4.0)
    link(f"{side}_shoulder_r_link", 0.5, "box", (0.07, 0.07, 0.07))
    joint(f"{side}_shoulder_r", "revolute", f"{side}_shoulder_p_link", f"{side}_shoulder_r_link", (0, sy * 0.03, 0), X, d(-10) if sy > 0 else d(-95), d(95) if sy > 0 else d(10), 80, 4.0)
    link(f"{side}_upper_arm", 2.0, "cylinder", (0.045, 0.25), com=(0, 0, -0.125))
    joint(f"{side}_shoulder_y", "revolute", f"{side}_shoulder_r_link", f"{side}_upper_arm", (0, 0, 0), Z, d(-90), d(90), 60, 4.0)
    link(f"{side}_forearm", 1.3, "cylinder", (0.04, 0.22), com=(0, 0, -0.11))
    joint(f"{side}_elbow_p", "revolute", f"{side}_upper_arm", f"{side}_forearm", (0, 0, -0.25), Y, d(-135), d(0), 60, 5.0)
    link(f"{side}_wrist_y_link", 0.3, "cylinder", (0.035, 0.04))
    joint(f"{side}_wrist_y", "revolute", f"{side}_forearm", f"{side}_wrist_y_link", (0, 0, -0.22), Z, d(-90), d(90), 20, 6.0)
    link(f"{side}_wrist_p_link", 0.3, "box", (0.05, 0.05, 0.04))
    joint(f"{side}_wrist_p", "revolute", f"{side}_wrist_y_link", f"{side}_wrist_p_link", (0, 0, -0.04), Y, d(-90), d(90), 20, 6.0)
    link(f"{side}_hand", 0.6, "box", (0.08, 0.05, 0.1), com=(0, 0, -0.06))
    joint(f"{side}_wrist_r", "revolute", f"{side}_wrist_p_link", f"{side}_hand", (0, 0, 0), X, d(-60), d(60), 20, 6.0)
    link(f"{side}_finger", 0.2, "box", (0.02, 0.04, 0.08), com=(0, 0, -0.04))
    joint(f"{side}_gripper", "revolute", f"{side}_hand", f"{side}_finger", (0.04, 0, -0.09), Y, d(-15), d(60), 10, 3.0)
    frame_link(f"{side}_palm")
    joint(f"{side}_palm_joint", "fixed", f"{side}_hand", f"{side}_palm", (0, 0, -0.11))
    frame_link(f"{side}_gripper_frame")
    joint(f"{side}_gripper_frame_joint", "fixed", f"{side}_hand", f"{side}_gripper_frame", (0.02, 0, -0.14))

text = (
    '<?xml version="1.0"?>\n'
    "<!-- Generated by assets/robots/generate_humanoid.py: edit that script, not this file. -->\n"
    '<robot name="stancekit_humanoid">\n' + "\n".join(links) + "\n" + "\n".join(joints) + "\n</robot>\n"
)
OUT.write_text(text)
moving = sum(1 for j in joints if 'type="fixed"' not in j)
print(f"wrote {OUT} ({moving} actuated joints)")
