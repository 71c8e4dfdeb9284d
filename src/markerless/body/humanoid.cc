#include "markerless/body/humanoid.h"

#include <numbers>

#include "markerless/geometry/angles.h"

namespace markerless {

namespace {

ChannelLimits Degrees(double lower, double upper) { return {lower * kDegree, upper * kDegree}; }

}  // namespace

Skeleton MakeSampleHumanoid(double height_m) {
  // Offsets below are for a 1.75 m person (pelvis 1.0 m above the soles, head top at 1.75 m).
  const double s = height_m / 1.75;
  using D = DofType;
  Skeleton skeleton;
  auto add = [&](const char* name, const char* parent, Eigen::Vector3d offset,
                 std::vector<DofType> channels, std::vector<ChannelLimits> limits = {}) {
    Joint joint;
    joint.name = name;
    joint.parent = parent ? skeleton.JointIndex(parent) : -1;
    joint.offset_in_parent = s * offset;
    joint.channels = std::move(channels);
    joint.limits = std::move(limits);
    joint.rotation_order = EulerOrder::ZYX();
    return skeleton.AddJoint(std::move(joint));
  };
  auto set_end = [&](int joint, Eigen::Vector3d tip) {
    skeleton.mutable_joint(joint).end_site = s * tip;
  };
  const ChannelLimits free_rotation = Degrees(-180, 180);
  add("root", nullptr, {0, 0, 0}, {D::kTx, D::kTy, D::kTz, D::kRx, D::kRy, D::kRz},
      {{}, {}, {}, free_rotation, free_rotation, free_rotation});
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;  // left is +X
    const std::string p = side == 0 ? "l" : "r";
    auto name = [&](const char* bone) { return p + bone; };
    add(name("hipjoint").c_str(), "root", {0, 0, 0}, {});
    add(name("femur").c_str(), name("hipjoint").c_str(), {x * 0.09, -0.07, 0.0},
        {D::kRx, D::kRy, D::kRz}, {Degrees(-160, 20), Degrees(-70, 70), Degrees(-60, 70)});
    add(name("tibia").c_str(), name("femur").c_str(), {0, -0.43, 0}, {D::kRx},
        {Degrees(-10, 170)});
    add(name("foot").c_str(), name("tibia").c_str(), {0, -0.43, 0}, {D::kRx, D::kRz},
        {Degrees(-45, 90), Degrees(-70, 20)});
    const int toes = add(name("toes").c_str(), name("foot").c_str(), {0, -0.07, 0.12}, {D::kRx},
                         {Degrees(-90, 20)});
    set_end(toes, {0, 0, 0.06});
  }
  add("lowerback", "root", {0, 0, 0}, {D::kRx, D::kRy, D::kRz},
      {Degrees(-20, 45), Degrees(-30, 30), Degrees(-30, 30)});
  add("upperback", "lowerback", {0, 0.14, 0}, {D::kRx, D::kRy, D::kRz},
      {Degrees(-20, 45), Degrees(-30, 30), Degrees(-30, 30)});
  add("thorax", "upperback", {0, 0.12, 0}, {D::kRx, D::kRy, D::kRz},
      {Degrees(-20, 45), Degrees(-30, 30), Degrees(-30, 30)});
  add("lowerneck", "thorax", {0, 0.18, 0}, {D::kRx, D::kRy, D::kRz},
      {Degrees(-45, 60), Degrees(-80, 80), Degrees(-45, 45)});
  add("upperneck", "lowerneck", {0, 0.06, 0}, {D::kRx, D::kRy, D::kRz},
      {Degrees(-45, 60), Degrees(-80, 80), Degrees(-45, 45)});
  const int head = add("head", "upperneck", {0, 0.06, 0}, {D::kRx, D::kRy, D::kRz},
                       {Degrees(-45, 60), Degrees(-80, 80), Degrees(-45, 45)});
  set_end(head, {0, 0.19, 0.02});
  for (int side = 0; side < 2; ++side) {
    const double x = side == 0 ? 1.0 : -1.0;
    const std::string p = side == 0 ? "l" : "r";
    auto name = [&](const char* bone) { return p + bone; };
    add(name("clavicle").c_str(), "thorax", {0, 0.18, 0}, {D::kRy, D::kRz},
        {Degrees(-20, 20), Degrees(-20, 20)});
    add(name("humerus").c_str(), name("clavicle").c_str(), {x * 0.17, 0.0, 0.0},
        {D::kRx, D::kRy, D::kRz}, {Degrees(-180, 180), Degrees(-180, 180), Degrees(-180, 180)});
    // Elbow flexion bends the forearm forward (+Z), a rotation about -x*Y for arms along x*X.
    add(name("radius").c_str(), name("humerus").c_str(), {x * 0.28, 0, 0}, {D::kRy},
        {side == 0 ? Degrees(-170, 10) : Degrees(-10, 170)});
    add(name("wrist").c_str(), name("radius").c_str(), {x * 0.25, 0, 0}, {D::kRx},
        {Degrees(-90, 90)});
    const int hand = add(name("hand").c_str(), name("wrist").c_str(), {x * 0.03, 0, 0},
                         {D::kRy, D::kRz}, {Degrees(-30, 30), Degrees(-80, 80)});
    set_end(hand, {x * 0.15, 0, 0});
  }
  return skeleton;
}

}  // namespace markerless
