#include "eval/prompt_checks.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "body/face.h"
#include "body/skeleton.h"

namespace hoidini::eval {

namespace {

using V3 = std::array<double, 3>;
constexpr double kDeg = 180 / M_PI;

double length(const V3& a) { return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }
V3 sub(const V3& a, const V3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

constexpr std::pair<StepKind, const char*> kSteps[] = {
    {StepKind::Lift, "lift"},   {StepKind::Place, "place"}, {StepKind::Drink, "drink"},       {StepKind::Inspect, "inspect"},
    {StepKind::Pour, "pour"},   {StepKind::Shake, "shake"}, {StepKind::Pass, "pass"},         {StepKind::Carry, "carry"},
    {StepKind::PutDown, "put_down"}, {StepKind::PutBack, "put_back"}};
constexpr std::pair<Direction, const char*> kDirections[] = {
    {Direction::Left, "left"}, {Direction::Right, "right"}, {Direction::Away, "away"}, {Direction::Toward, "toward"}};
constexpr std::pair<HandLabel, const char*> kHands[] = {
    {HandLabel::Either, "either"}, {HandLabel::Left, "left"}, {HandLabel::Right, "right"}, {HandLabel::Both, "both"}};
constexpr std::pair<EndLabel, const char*> kEnds[] = {{EndLabel::Unspecified, "unspecified"},
                                                      {EndLabel::Held, "held"},
                                                      {EndLabel::OnTable, "on_table"},
                                                      {EndLabel::AtStart, "at_start"}};

template <class E, size_t N>
std::optional<E> find(const std::pair<E, const char*> (&table)[N], const std::string& name) {
  for (const auto& [e, n] : table)
    if (name == n) return e;
  return std::nullopt;
}
template <class E, size_t N>
const char* name_of(const std::pair<E, const char*> (&table)[N], E e) {
  for (const auto& [x, n] : table)
    if (x == e) return n;
  return "?";
}

// What every check reads, computed once: per frame the object's lowest height, its posed
// bounding-box centre and its up axis's tilt, which frames are lifted, and which are handled (lifted,
// or the centre moving at slide_speed or more: a slide along the top is handled too).
struct Track {
  std::vector<double> low, tilt_deg;
  std::vector<V3> centre;
  std::vector<bool> lifted, handled;
};

Track track(const MotionView& m, const PromptCheckLimits& lim) {
  Track t;
  const geometry::Bounds box = geometry::bounds(m.object->mesh());
  const geometry::Vec3d c = box.center();
  const float cf[3] = {float(c[0]), float(c[1]), float(c[2])};
  for (int64_t f = 0; f < m.frames; ++f) {
    t.low.push_back(m.object_low(f));
    t.centre.push_back(m.object_point(f, cf));
    t.tilt_deg.push_back(std::acos(std::clamp(double(m.object_rot[9 * f + 8]), -1.0, 1.0)) * kDeg);
  }
  // The speed over the two frames around f (one at either end), so one frame's jitter is not a slide.
  const auto speed = [&](int64_t f) {
    const int64_t a = std::max<int64_t>(f - 1, 0), b = std::min<int64_t>(f + 1, m.frames - 1);
    return b > a ? length(sub(t.centre[b], t.centre[a])) * m.fps / double(b - a) : 0.0;
  };
  for (int64_t f = 0; f < m.frames; ++f) {
    t.lifted.push_back(t.low[f] >= t.low[0] + lim.lift_height / 2);
    t.handled.push_back(t.lifted.back() || speed(f) >= lim.slide_speed);
  }
  return t;
}

// The share of the frames `over` (lifted or handled) in which hand h touches (both hands at once for
// h = 2).
double hold_share(const MotionView& m, const std::vector<bool>& over, int h) {
  int64_t n = 0, of = 0;
  for (int64_t f = 0; f < m.frames; ++f) {
    if (!over[f]) continue;
    ++of;
    n += h == 2 ? m.touches(f, 0) && m.touches(f, 1) : m.touches(f, h);
  }
  return of ? double(n) / double(of) : 0;
}

// Per frame, the rim's nearest distance to the mouth point (m).
std::vector<double> drink_distances(const MotionView& m, const PromptCheckLimits& lim) {
  const geometry::Mesh& mesh = m.object->mesh();
  const geometry::Bounds box = geometry::bounds(mesh);
  const double top = box.hi[2] - lim.rim_fraction * (double(box.hi[2]) - box.lo[2]);
  const V3 mouth_rest = body::rest_mouth_point(*m.body);
  std::vector<double> d(m.frames, std::numeric_limits<double>::infinity());
  for (int64_t f = 0; f < m.frames; ++f) {
    const V3 mouth = body::posed_on_joint(*m.body, body::kHead, mouth_rest, m.joints + 3 * f * body::kJoints,
                                          m.global_rot + 9 * f * body::kJoints);
    for (int64_t v = 0; v < mesh.num_vertices(); ++v)
      if (mesh.vertex(v)[2] >= top)
        d[f] = std::min(d[f], length(sub(m.object_point(f, mesh.vertex(v)), mouth)));
  }
  return d;
}

// Per frame, the angle between the head's facing and the object (degrees); 180 in frames not
// lifted or with the object beyond inspect_distance of the head.
std::vector<double> gaze_angles(const MotionView& m, const Track& t, const PromptCheckLimits& lim) {
  std::vector<double> a(m.frames, 180);
  for (int64_t f = 0; f < m.frames; ++f) {
    if (!t.lifted[f]) continue;
    const float* head = m.joint(f, body::kHead);
    const V3 to = sub(t.centre[f], {head[0], head[1], head[2]});
    if (length(to) > lim.inspect_distance) continue;
    const float* r = m.global_rot + 9 * (f * body::kJoints + body::kHead);
    const V3 facing{r[1], r[4], r[7]};  // R (0, 1, 0)
    a[f] = std::acos(std::clamp(dot(facing, to) / length(to), -1.0, 1.0)) * kDeg;
  }
  return a;
}

// The frames of the swings of the centre about its moving average, along the axis with the most.
std::vector<int64_t> shake_swings(const MotionView& m, const Track& t, const PromptCheckLimits& lim) {
  const int64_t F = m.frames, half = std::max<int64_t>(1, std::llround(lim.shake_window * m.fps / 2));
  std::vector<V3> d(F);
  for (int64_t f = 0; f < F; ++f) {
    V3 avg{0, 0, 0};
    int64_t n = 0;
    for (int64_t g = std::max<int64_t>(0, f - half); g <= std::min(F - 1, f + half); ++g, ++n)
      for (int k = 0; k < 3; ++k) avg[k] += t.centre[g][k];
    for (int k = 0; k < 3; ++k) d[f][k] = t.centre[f][k] - avg[k] / double(n);
  }
  // Per axis (a lift's ramps swing once along z and would own a common main direction), the
  // alternations between the two sides past the amplitude; the most of the three.
  std::vector<int64_t> most;
  for (int k = 0; k < 3; ++k) {
    std::vector<int64_t> swings;
    int side = 0;
    for (int64_t f = 0; f < F; ++f) {
      if (d[f][k] >= lim.shake_amplitude && side != 1) swings.push_back(f), side = 1;
      if (d[f][k] <= -lim.shake_amplitude && side != -1) swings.push_back(f), side = -1;
    }
    if (swings.size() > most.size()) most = std::move(swings);
  }
  return most;
}

// The hands that alone hold the object at its first and last lifted frames held by exactly one.
std::array<int, 2> first_and_last_holder(const MotionView& m, const Track& t) {
  std::array<int, 2> h{-1, -1};
  for (int64_t f = 0; f < m.frames; ++f) {
    if (!t.lifted[f] || m.touches(f, 0) == m.touches(f, 1)) continue;
    const int who = m.touches(f, 0) ? 0 : 1;
    if (h[0] < 0) h[0] = who;
    h[1] = who;
  }
  return h;
}

// The move from the first frame to frame f: how far the object's centre went horizontally, and
// along a direction of the person's frame.
double moved(const Track& t, int64_t f) {
  const V3 d = sub(t.centre[size_t(f)], t.centre.front());
  return std::hypot(d[0], d[1]);
}
double moved_along(const MotionView& m, const Track& t, Direction dir, int64_t f) {
  const PersonFrame p = person_frame(m);
  const V3 u = dir == Direction::Right ? p.right
               : dir == Direction::Left ? V3{-p.right[0], -p.right[1], 0}
               : dir == Direction::Away ? p.forward
                                        : V3{-p.forward[0], -p.forward[1], 0};
  const V3 d = sub(t.centre[size_t(f)], t.centre.front());
  return d[0] * u[0] + d[1] * u[1];
}

// The largest distance any object vertex moves over the n frames before frame f (fewer near the
// start), m.
double motion_before(const MotionView& m, int64_t f, int64_t n) {
  double motion = 0;
  for (int64_t g = std::max<int64_t>(0, f - n); g < f; ++g) motion = std::max(motion, m.object_motion(g, f));
  return motion;
}

bool at_table(const MotionView& m, int64_t f) {
  return m.table->at_table_height(m.object->mesh(), m.object_rot + 9 * f, m.object_trans + 3 * f);
}

// put_down's figure: the object's motion over the last still_seconds (m), and whether it rests then.
bool rests_at_end(const MotionView& m, const PromptCheckLimits& lim, double& motion) {
  const int64_t last = m.frames - 1;
  motion = motion_before(m, last, std::llround(lim.still_seconds * m.fps));
  return at_table(m, last) && motion <= lim.still_motion && !m.touches(last);
}

// The frames at which the object rests on the table, a hand touching or not: at table height, every
// vertex within still_motion of where it is over the still_seconds before.
std::vector<int64_t> rest_frames(const MotionView& m, const PromptCheckLimits& lim) {
  const int64_t n = std::max<int64_t>(1, std::llround(lim.still_seconds * m.fps));
  std::vector<int64_t> out;
  for (int64_t f = n; f < m.frames; ++f)
    if (at_table(m, f) && motion_before(m, f, n) <= lim.still_motion) out.push_back(f);
  return out;
}

// The first and last frames in which a timed step is met (drink, inspect, pour, shake, pass); -1 when
// never or for another step.
struct Met {
  int64_t first = -1, last = -1;
  void add(int64_t f) { first = first < 0 ? f : first, last = f; }
  // Every frame whose value is met.
  template <class Pred>
  static Met where(const std::vector<double>& v, Pred met) {
    Met out;
    for (size_t f = 0; f < v.size(); ++f)
      if (met(v[f])) out.add(int64_t(f));
    return out;
  }
};

bool timed(StepKind k) {
  return k == StepKind::Drink || k == StepKind::Inspect || k == StepKind::Pour || k == StepKind::Shake ||
         k == StepKind::Pass;
}

// The frames in which the hand that holds it last holds it alone, after the hand-over.
Met handed_over(const MotionView& m, const Track& t, const std::array<int, 2>& h) {
  Met out;
  if (h[0] < 0 || h[1] < 0 || h[0] == h[1]) return out;
  for (int64_t f = 0; f < m.frames; ++f)
    if (t.lifted[f] && m.touches(f, h[1]) && !m.touches(f, h[0])) out.add(f);
  return out;
}

// A place or a carry. The last step is judged at the end (it rests there, no hand touching); one
// that later steps follow (a put-back, a look) where it rests on the table on the way, at the rest
// that moved it the most.
CheckResult place_check(const MotionView& m, const Track& t, const AskedStep& s, const PromptCheckLimits& lim,
                        bool later) {
  const auto figure = [&](int64_t f) {
    return s.direction == Direction::None ? moved(t, f) : moved_along(m, t, s.direction, f);
  };
  double motion = 0;
  int64_t at = m.frames - 1;
  bool rests = rests_at_end(m, lim, motion);
  if (later) {
    const std::vector<int64_t> r = rest_frames(m, lim);
    rests = !r.empty();
    if (rests)
      at = *std::max_element(r.begin(), r.end(), [&](int64_t x, int64_t y) { return figure(x) < figure(y); });
  }
  const double total = moved(t, at), value = figure(at);
  bool ok = rests && total >= lim.place_distance && value >= lim.place_distance;
  if (s.direction != Direction::None) ok = ok && value >= lim.direction_share * total;
  if (s.distance_m)
    ok = ok && std::abs(value - *s.distance_m) <= std::max(0.05, lim.distance_tolerance * *s.distance_m);
  if (s.kind == StepKind::Carry) ok = ok && hold_share(m, t.lifted, 2) >= lim.carry_share;
  return {step_name(s.kind), ok, value};
}

// One step's check; `later`: other steps follow it in the labels. `met` gets a timed step's frames.
CheckResult step_check(const MotionView& m, const Track& t, const AskedStep& s, const PromptCheckLimits& lim,
                       bool later = false, Met* met = nullptr) {
  CheckResult c{step_name(s.kind), false, 0};
  Met when;
  double motion = 0;
  switch (s.kind) {
    case StepKind::Lift: {
      double rise = 0;
      for (double low : t.low) rise = std::max(rise, low - t.low[0]);
      c.value = rise, c.passed = rise >= lim.lift_height;
      break;
    }
    case StepKind::Drink: {
      const std::vector<double> d = drink_distances(m, lim);
      c.value = *std::min_element(d.begin(), d.end()), c.passed = c.value <= lim.mouth_distance;
      when = Met::where(d, [&](double x) { return x <= lim.mouth_distance; });
      break;
    }
    case StepKind::Inspect: {
      const std::vector<double> a = gaze_angles(m, t, lim);
      c.value = *std::min_element(a.begin(), a.end()), c.passed = c.value <= lim.gaze_angle;
      when = Met::where(a, [&](double x) { return x <= lim.gaze_angle; });
      break;
    }
    case StepKind::Pour:
      c.value = *std::max_element(t.tilt_deg.begin(), t.tilt_deg.end()), c.passed = c.value >= lim.pour_tilt;
      when = Met::where(t.tilt_deg, [&](double x) { return x >= lim.pour_tilt; });
      break;
    case StepKind::Shake: {
      const std::vector<int64_t> swings = shake_swings(m, t, lim);
      c.value = double(swings.size()), c.passed = c.value >= lim.shake_swings;
      if (c.passed)
        when = {swings[size_t(lim.shake_swings) - 1], swings.back()};  // met from the last swing it needs
      break;
    }
    case StepKind::Pass: {
      const std::array<int, 2> h = first_and_last_holder(m, t);
      c.value = h[0] >= 0 && h[1] >= 0 && h[0] != h[1], c.passed = c.value > 0;
      when = handed_over(m, t, h);
      break;
    }
    case StepKind::Place:
    case StepKind::Carry:
      c = place_check(m, t, s, lim, later);
      break;
    case StepKind::PutDown:
      c.passed = rests_at_end(m, lim, motion), c.value = motion;
      break;
    case StepKind::PutBack:
      c.passed = rests_at_end(m, lim, motion), c.value = length(sub(t.centre.back(), t.centre.front()));
      c.passed = c.passed && c.value <= lim.back_distance;
      break;
  }
  if (met) *met = when;
  return c;
}

// Consecutive timed steps of the labels, both met, in the order asked: the earlier is met at a frame
// no later than the last frame the next one is (1 or 0). Nullopt with fewer than two timed steps.
std::optional<CheckResult> order_check(const std::vector<AskedStep>& steps, const std::vector<Met>& met) {
  std::vector<Met> asked;
  for (size_t i = 0; i < steps.size(); ++i)
    if (timed(steps[i].kind)) asked.push_back(met[i]);
  if (asked.size() < 2) return std::nullopt;
  CheckResult c{"order", true, 1};
  for (size_t i = 0; i + 1 < asked.size(); ++i)
    if (asked[i].first >= 0 && asked[i + 1].last >= 0 && asked[i].first > asked[i + 1].last)
      c.passed = false, c.value = 0;
  return c;
}

// A pass's named hand is the one it starts in ("from your left hand to your right"): the first
// holder; otherwise the hand's share of the handled frames (lifted or sliding).
CheckResult hand_check(const MotionView& m, const Track& t, const PromptLabels& labels, const PromptCheckLimits& lim) {
  const double left = hold_share(m, t.handled, 0), right = hold_share(m, t.handled, 1);
  CheckResult c{"hand", false, 0};
  const bool pass = std::any_of(labels.steps.begin(), labels.steps.end(),
                                [](const AskedStep& s) { return s.kind == StepKind::Pass; });
  if (pass && (labels.hand == HandLabel::Left || labels.hand == HandLabel::Right)) {
    c.value = first_and_last_holder(m, t)[0] == (labels.hand == HandLabel::Left ? 0 : 1), c.passed = c.value > 0;
    return c;
  }
  switch (labels.hand) {
    case HandLabel::Left: c.value = left, c.passed = left >= lim.hold_share && left > right; break;
    case HandLabel::Right: c.value = right, c.passed = right >= lim.hold_share && right > left; break;
    case HandLabel::Both: c.value = std::min(left, right), c.passed = c.value >= lim.hold_share; break;
    case HandLabel::Either: c.value = std::max(left, right), c.passed = c.value >= lim.hold_share; break;
  }
  return c;
}

}  // namespace

const char* step_name(StepKind k) { return name_of(kSteps, k); }
std::optional<StepKind> find_step(const std::string& n) { return find(kSteps, n); }
std::optional<Direction> find_direction(const std::string& n) { return find(kDirections, n); }
std::optional<HandLabel> find_hand(const std::string& n) { return find(kHands, n); }
std::optional<EndLabel> find_end(const std::string& n) { return find(kEnds, n); }
const char* hand_name(HandLabel h) { return name_of(kHands, h); }
const char* end_name(EndLabel e) { return name_of(kEnds, e); }

bool PromptChecks::passed() const {
  return std::all_of(checks.begin(), checks.end(), [](const CheckResult& c) { return c.passed; });
}

CheckResult interaction_check(const MotionView& m, const PromptCheckLimits& lim) {
  double travel = 0;
  for (int64_t f = 1; f < m.frames; ++f) travel = std::max(travel, m.object_motion(0, f));
  return {"interaction", contact_span(m)[0] >= 0 && travel >= lim.min_travel, travel};
}

PromptChecks prompt_checks(const MotionView& m, const PromptLabels& labels, const PromptCheckLimits& lim) {
  PromptChecks out;
  out.checks.push_back(interaction_check(m, lim));
  const Track t = track(m, lim);
  std::vector<Met> met(labels.steps.size());
  for (size_t i = 0; i < labels.steps.size(); ++i)
    out.checks.push_back(step_check(m, t, labels.steps[i], lim, i + 1 < labels.steps.size(), &met[i]));
  if (const std::optional<CheckResult> order = order_check(labels.steps, met)) out.checks.push_back(*order);
  out.checks.push_back(hand_check(m, t, labels, lim));
  double motion = 0;
  CheckResult end{"end", true, 0};
  if (labels.end == EndLabel::Held) end.passed = m.touches(m.frames - 1), end.value = end.passed;
  if (labels.end == EndLabel::OnTable) end.passed = rests_at_end(m, lim, motion), end.value = motion;
  if (labels.end == EndLabel::AtStart) end = step_check(m, t, {StepKind::PutBack}, lim), end.name = "end";
  if (labels.end != EndLabel::Unspecified) out.checks.push_back(end);
  return out;
}

}  // namespace hoidini::eval
