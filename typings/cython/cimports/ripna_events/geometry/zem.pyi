from ripna_events.geometry.zem import Prediction as Prediction
from ripna_events.geometry.zem import in_conflict as in_conflict
from ripna_events.geometry.zem import predict as predict
from ripna_events.geometry.zem import relative_state as relative_state
