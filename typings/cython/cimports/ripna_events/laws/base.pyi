from ripna_events.laws.base import Command as Command
from ripna_events.laws.base import Observation as Observation
from ripna_events.laws.base import Own as Own
