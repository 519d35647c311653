// The actor's build: a few scale factors applied to the shipped body's skeleton and skin, so that
// the simulator can render (and a model be trained for) a person other than the MakeHuman mesh.
//
// Each factor is 1 for the shipped body and lies in [k_body_shape_min, k_body_shape_max]:
//  - height: the whole body, about the lowest point of the feet (the floor);
//  - arms: upper arm, forearm and hand (bone lengths, the hand uniformly);
//  - legs: thigh, shin and foot (bone lengths, the foot uniformly);
//  - shoulders: the lateral (x) extent of the clavicle and shoulder bones, so the distance between
//    the shoulder joints scales by it;
//  - girth: the skin's distance from the bones of the torso (horizontally, about each spine
//    joint), the upper arms, forearms, thighs and shins; no bone moves.
// The skin follows its bones through the skinning weights: each vertex moves by the weighted
// blend of its joints' rest maps, so the shaped mesh stays as smooth as the shipped one. After
// shaping, the body is moved vertically so that its lowest point is where the shipped body's is:
// the feet stay on the floor of the actor frame.
#pragma once
#include <mocap/sim/body.h>

#include <string>

namespace mocap::sim {

inline constexpr double k_body_shape_min = 0.7;
inline constexpr double k_body_shape_max = 1.4;

struct BodyShape {
  double height = 1;     ///< stature factor
  double arms = 1;       ///< arm length factor
  double legs = 1;       ///< leg length factor
  double shoulders = 1;  ///< shoulder width factor
  double girth = 1;      ///< limb and torso thickness factor

  /// True when every factor is exactly 1 (the shipped body).
  bool is_default() const;
  /// "height=1,arms=1.03,legs=1,shoulders=1,girth=0.95" (shortest round-trip numbers): a spec
  /// parse_body_shape reads back to the same shape.
  std::string text() const;
};

/// Parses "height=1.04,arms=0.97,..." (any subset; the others 1), "" (the shipped body), or the
/// path of a JSON file holding one object with those keys as numbers (missing keys are 1): a text
/// ending in ".json" or without '=' is a path. Throws Error naming the file or spec
/// and the key or value: unknown key, not a number, a value outside [0.7, 1.4], malformed JSON.
BodyShape parse_body_shape(const std::string& spec_or_path);

/// Writes `shape` as a JSON object to `path` atomically (PATH.partial, then a rename). Throws
/// Error "PATH: what" if it cannot.
void write_body_shape_json(const std::string& path, const BodyShape& shape);

/// `body` shaped by `shape`. At factors of exactly 1 every vertex, joint offset, tail and bind
/// matrix is bit-identical to `body`'s. Joints are classed by their nearest ancestor among
/// MakeHuman's root, neck01, clavicle, upperarm01, wrist, upperleg01 and foot (.L and .R); a joint
/// with none of them above it is torso. Throws Error if a factor is
/// outside the range.
Body shape_body(const Body& body, const BodyShape& shape);

/// Stature (m): highest minus lowest rest vertex.
double body_stature_m(const Body& body);

}  // namespace mocap::sim
