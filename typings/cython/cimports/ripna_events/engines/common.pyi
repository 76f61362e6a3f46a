from ripna_events.engines.common import Craft as Craft
from ripna_events.engines.common import decide as decide
