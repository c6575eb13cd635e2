"""Housing flexbody: modal bodies (covers + stator) and their construction."""

from motorjax.flexbody.modal import ModalBody, housing_from_config

__all__ = ["ModalBody", "housing_from_config"]
