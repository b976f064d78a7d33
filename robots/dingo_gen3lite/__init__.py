from .dingo_gen3lite import DingoGen3Lite
