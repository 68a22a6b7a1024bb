# Paper 7.11, second robot: the figure-22 field driving motion along -x.
name: centerline_reverse
type: centerline
speed: 1.0
gain: 1.0
direction: -1
