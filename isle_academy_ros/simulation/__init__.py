"""The PyBullet twin of the patient side: arms under position drives, table, props, contacts."""
