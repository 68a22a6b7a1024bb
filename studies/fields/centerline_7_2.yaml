# Paper 7.2 (figure 22): move along +x at constant speed and keep y = 0 (gx = speed, gy = -gain y).
name: centerline
type: centerline
speed: 1.0
gain: 1.0
direction: 1
