from ripna_events.engines.pairs import Aircraft as Aircraft
from ripna_events.engines.pairs import Airspace as Airspace
from ripna_events.engines.pairs import Config as Config
from ripna_events.engines.pairs import Pair as Pair
from ripna_events.engines.pairs import PairWork as PairWork
from ripna_events.engines.pairs import Record as Record
