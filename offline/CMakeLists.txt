# trainer and evaluator
