# defect: the file holds only this comment (no mapping)
