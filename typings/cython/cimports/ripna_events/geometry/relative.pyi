from ripna_events.geometry.relative import Relative as Relative
from ripna_events.geometry.relative import far_apart as far_apart
from ripna_events.geometry.relative import hypot as hypot
from ripna_events.geometry.relative import motion as motion
from ripna_events.geometry.relative import motion_of as motion_of
from ripna_events.geometry.relative import relative_of as relative_of
from ripna_events.geometry.relative import separation as separation
