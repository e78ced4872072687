# placeholder, replaced by `transition-detector train`
detector: {}
classifiers:
  walk_to_sit: {intervals: [[0.0, .inf]]}
  sit_to_walk: {intervals: [[-.inf, 0.0]]}
  walk_to_stair_ascent: {intervals: [[45.0, .inf]]}
  stair_ascent_to_walk: {intervals: [[-.inf, 42.0]]}
  walk_to_stair_descent: {intervals: [[13.0, .inf]]}
  stair_descent_to_walk: {intervals: [[-.inf, 12.0]]}
