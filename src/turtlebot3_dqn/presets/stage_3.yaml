# Reference stage 3: the four cylinders as one group turning about the origin (world stage_3).
extends: stage_2
description: "reference stage 3: the cylinder group turns about the origin"
stage: 3
world: stage_3
termination: {max_steps: 501}
