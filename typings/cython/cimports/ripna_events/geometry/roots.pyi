from ripna_events.geometry.roots import Smooth as Smooth
from ripna_events.geometry.roots import _isolate as _isolate
from ripna_events.geometry.roots import _newton_bracketed as _newton_bracketed
